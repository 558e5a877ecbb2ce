# server/daemon
