# Periodic status of curbd, published on rt/curb/health.

uint8 STATE_CONFIGURING=0
uint8 STATE_ACTIVE=1
uint8 STATE_SHUTTING_DOWN=2

# Time of the report (system clock) and frame "" (no poses).
std_msgs/Header header

# Lifecycle state, one of STATE_*.
uint8 state

# Backend serving the constraints: "rule_based", "learned" or "learned_dense".
string backend

# Model directory of a learned backend ("" for rule_based).
string model

# Scenes received on rt/curb/scene since start.
uint64 scenes_received

# Scenes dropped because a newer one arrived before they were processed (latest wins).
uint64 scenes_dropped

# Drivable areas published on rt/curb/drivable_area since start.
uint64 areas_published

# Service requests answered with OK since start.
uint64 requests_ok

# Service requests answered with a non-OK status since start (including rejections).
uint64 requests_failed

# Service requests rejected because the queue was full (RESOURCE_EXHAUSTED) since start.
uint64 requests_rejected

# Service requests answered on the DDS thread that received them (cheap requests, no hand-off
# to a worker; curbd's inline_max_compute_s) since start. Included in requests_ok / _failed.
uint64 requests_inline

# Samples received on any of curbd's topics (scenes, requests) that could not be decoded:
# malformed CDR, counts or strings beyond curbd's limits, oversized samples. Dropped (a request
# is answered with the reason when its sample identity is known) since start.
uint64 samples_rejected

# Replies curbd dropped because the requester's reply reader did not match within
# reply_match_timeout_s (a requester that never reads its replies, or one that went away).
uint64 replies_dropped

# Service requests waiting for a worker now.
uint32 queue_depth

# Capacity of the request queue.
uint32 queue_capacity

# Seconds since curbd became active, s.
float64 uptime_s
