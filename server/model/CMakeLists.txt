# server/model
