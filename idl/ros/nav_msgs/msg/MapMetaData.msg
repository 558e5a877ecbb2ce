# Upstream ROS 2 definition (nav_msgs/msg/MapMetaData), kept here only to generate the DDS types.
# Basic information about an occupancy grid.

# The time at which the map was loaded.
builtin_interfaces/Time map_load_time

# The map resolution, m/cell.
float32 resolution

# Map width (cells along the origin's x axis).
uint32 width

# Map height (cells along the origin's y axis).
uint32 height

# The origin of the map: the pose of the corner of cell (0, 0) in the header's frame.
geometry_msgs/Pose origin
