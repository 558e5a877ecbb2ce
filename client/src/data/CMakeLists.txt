# curb::data (see issue)
