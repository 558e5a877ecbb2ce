# unit tests: road
