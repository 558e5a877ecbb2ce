# Upstream ROS 2 definition (std_msgs/msg/Header), kept here only to generate the DDS types.
# Timestamp and frame of a message.

# Time of the data (scene time for Curb's messages).
builtin_interfaces/Time stamp

# Frame every pose of the message is expressed in.
string frame_id
