# Upstream ROS 2 definition (geometry_msgs/msg/Quaternion), kept here only to generate the DDS
# types. An orientation as a unit quaternion (x, y, z, w).

float64 x 0
float64 y 0
float64 z 0
float64 w 1
