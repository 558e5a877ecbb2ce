# server/grid
