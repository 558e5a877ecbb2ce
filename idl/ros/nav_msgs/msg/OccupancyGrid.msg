# Upstream ROS 2 definition (nav_msgs/msg/OccupancyGrid), kept here only to generate the DDS types.
# A 2-D grid map in which each cell is the probability of occupancy.

std_msgs/Header header

# Metadata of the grid.
MapMetaData info

# Row-major (row = y, starting at the origin) occupancy probabilities in percent, 0..100;
# -1 means unknown.
int8[] data
