# Upstream ROS 2 definition (builtin_interfaces/msg/Time), kept here only to generate the DDS
# types; a ROS 2 workspace uses its own copy.
# Time since the Unix epoch (system clock), split into seconds and nanoseconds.

# Whole seconds, s.
int32 sec

# Nanoseconds within the second, 0..999999999, ns.
uint32 nanosec
