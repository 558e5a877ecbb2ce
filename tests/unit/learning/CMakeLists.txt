# unit tests: learning
