# Upstream ROS 2 definition (geometry_msgs/msg/Point), kept here only to generate the DDS types.
# A position in 3-D space, m.

float64 x
float64 y
float64 z
