# Everything a planner knows at one instant: the ego, the other road users and the road.
# Published by planners on rt/curb/scene; also the input of both Curb services.

# header.stamp: time of the scene (recording time for logged data); every t_s in this
# message is relative to it. header.frame_id: frame of every pose in this message.
std_msgs/Header header

# The ego vehicle (its predicted_path is ignored).
ObjectState ego

# The other road users.
ObjectState[] objects

# The road.
RoadGeometry road
