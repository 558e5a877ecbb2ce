# Upstream ROS 2 definition (geometry_msgs/msg/Pose), kept here only to generate the DDS types.
# A pose: position (m) and orientation.

Point position
Quaternion orientation
