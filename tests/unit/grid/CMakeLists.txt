# unit tests: grid
