# curb::road (see issue)
