# curbd: the constraint server (docs/service.md has the full reference).
# Relative paths are resolved against the data root: CURB_DATA_DIR, else <prefix>/share/curb for
# an installed curbd, else the working directory (a checkout: the repository root).

# Constraint backend: rule_based | learned | learned_dense | learned_distilled (g's distilled
# student, in model directories `curb distill` extended, as models/default; curbd refuses to
# start when the directory has none).
# learned_distilled fits a planner's cycle on 2 cores (a check of 91 candidates x 11 poses:
# 11.0 ms p99 end to end, target 15 ms; learned_dense 12.5 ms; README "Topics and services") and
# in the cross-validation collides and leaves the road far less than learned_dense (0.30 / 0.19
# against 1.22 / 1.62 %, no solution 1.01 against 0.98 %); learned (g, the paper's model)
# leaves no solution less often (0.78 %) but takes 58 ms per check; rule_based needs no model.
backend: learned_distilled
# Model directory of the learned backends (written by `curb train`).
model_dir: models/default
# Config of the rule_based backend.
rule_based_config: config/rule_based.yaml

# DDS domain (overridden by --domain) and Fast DDS XML profile file (overridden by --profile).
domain_id: 0
fastdds_profile_file: config/fastdds_production.xml
# DDS partition of every endpoint ("" = the default partition, where ROS 2 tools look): curbd
# replicas in different partitions of one domain serve disjoint sets of planners, each planner
# naming its partition (ClientOptions::partition, `curb --partition`).
partition: ""

# Request workers (each owns one backend instance) and the bound of the request queue:
# a request arriving at a full queue is answered RESOURCE_EXHAUSTED.
worker_threads: 2
queue_capacity: 64
# Deadline of requests that carry none (deadline 0), s.
default_deadline_s: 1.0
# Admission by expected wait: a request that would wait for a worker longer than this many
# recent compute times of its service (the jobs ahead of it, shared by the workers), or whose
# expected wait plus compute ends past its deadline, is answered RESOURCE_EXHAUSTED at once,
# before any conversion. Admitted requests then finish within about (1 + this) compute times
# under any load. 0 = shed only when queue_capacity is reached.
shed_wait_factor: 1.0
# Period of rt/curb/health, s.
health_period_s: 1.0
# How long a reply waits for the requester's reply reader to be discovered, s (deferred: no
# thread waits; a reply whose reader does not match in time is dropped and counted in health).
reply_match_timeout_s: 1.0
# A request of a service (check or area) whose recent compute time is at most this is answered
# on the DDS thread that received it when no other request waits behind it, saving the hand-off to a worker (0.1-0.2 ms); it delays messages arriving
# meanwhile by at most that time. 15 ms: rule_based (0.3 ms) and learned_dense (7 ms) checks
# inline when idle, learned g (30 ms) always on the workers. 0 = always the workers. s.
inline_max_compute_s: 0.015
# debug | info | warning | error
log_level: info
# The drivable area as Nav2 reads it: axis-aligned nav_msgs/OccupancyGrid in the scene frame
# (-1 outside the mask, 0 free .. 100 occupied), cell size in m, and how many time slices are
# published (slice 0 on rt/curb/drivable_area/grid, slice k on rt/curb/drivable_area/grid/t<k>).
grid_resolution_m: 0.5
grid_slices: 11
# curbd in the ROS 2 graph (`ros2 node list` shows /curbd): the distribution of the ROS 2 tools
# on the domain (humble | iron | jazzy: ros_discovery_info's GID layout differs between them)
# and curbd's node namespace.
ros_distribution: humble
ros_namespace: /

# Incoming message limits: larger messages are answered RESOURCE_EXHAUSTED naming the field.
# Checked on the raw sample before anything is allocated for it (max_sample_bytes: its
# serialized size; a check of 91 candidates x 51 poses is ~220 KB).
limits:
  max_objects: 256
  max_trajectory_points: 512
  max_candidates: 1024
  max_polyline_points: 20000
  max_markings: 64
  max_string_length: 256
  max_grid_cells: 1048576
  max_slices: 64
  max_sample_bytes: 16777216
