# curb::client (see issue)
