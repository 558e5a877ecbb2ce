# The verdict for one candidate trajectory (in the manner of Nav2's IsPathValid).

uint8 REASON_NONE=0
uint8 REASON_OFF_ROAD=1
uint8 REASON_COLLISION=2
uint8 REASON_TIME_GAP=3
uint8 REASON_LEARNED_CONSTRAINT=4
uint8 REASON_OUTSIDE_GRID=5
uint8 REASON_INVALID_INPUT=6

# True when the trajectory is allowed.
bool is_valid

# Index into the candidate's points of the first violation, -1 when valid.
int32 first_violation_index

# t_s of that point, s (0 when valid).
float64 first_violation_time_s

# Why the trajectory is not allowed, one of REASON_*.
uint8 reason

# Distance to the decision boundary: rule-based backends give the smallest clearance, m
# (negative when violated); learned backends the smallest logit of "free".
float64 margin
