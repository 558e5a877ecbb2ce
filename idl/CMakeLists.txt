# DDS interface definitions (curb_msgs).
