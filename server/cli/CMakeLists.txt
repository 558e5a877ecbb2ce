# server/cli
