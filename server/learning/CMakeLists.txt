# server/learning
