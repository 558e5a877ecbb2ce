# curbd on Kubernetes: its config (config/curbd.yaml) and Fast DDS profile
# (config/fastdds_discovery_client.xml) as a ConfigMap, verbatim copies of the shipped files
# (DeploymentFiles, tests/integration, fails when they drift), and a Deployment of replicas of one
# partition. Clients of the partition spread over the replicas and move when one goes away
# (docs/deployment.md). Discovery goes through deploy/k8s/discovery-server.yaml's Service.
# Resources from the benchmarks on 2 cores (README, "Deployment"): curbd's RSS stays under
# 170 MB under the load test; a replica computes on worker_threads (2) cores.
apiVersion: v1
kind: ConfigMap
metadata:
  name: curbd-config
data:
  curbd.yaml: |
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
  fastdds_discovery_client.xml: |
    <?xml version="1.0" encoding="UTF-8"?>
    <!-- Fast DDS profile for FLEETS (simulation hosts, Kubernetes, compose): discovery through Fast DDS
         Discovery Servers instead of multicast, UDPv4 for user data, no shared memory.
         The servers come from the environment, as for ROS 2 nodes: ROS_DISCOVERY_SERVER lists them
         ("host:port;host:port", the position in the list being the server id given to
         `fastdds discovery -i ID`), and Fast DDS then makes every participant of this profile a
         discovery CLIENT of each listed server; with two servers listed, either one keeps discovery
         working for new participants (deploy/docker/compose.yaml, deploy/k8s/). Without
         ROS_DISCOVERY_SERVER the participant announces itself to 127.0.0.1 only (its initial peer):
         it never falls back to multicast, and finds nothing off its host.
         Shard planners across curbd replicas with curbd's `partition` key (docs/deployment.md).
         Endpoint QoS profiles (<name>_writer / <name>_reader) equal the defaults in idl/src/wire.cpp. -->
    <dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
      <profiles>
        <transport_descriptors>
          <transport_descriptor>
            <transport_id>curb_udp</transport_id>
            <type>UDPv4</type>
            <!-- 4 MiB socket buffers, as in config/fastdds_production.xml. -->
            <sendBufferSize>4194304</sendBufferSize>
            <receiveBufferSize>4194304</receiveBufferSize>
          </transport_descriptor>
        </transport_descriptors>

        <participant profile_name="curb_participant">
          <rtps>
            <userTransports>
              <transport_id>curb_udp</transport_id>
            </userTransports>
            <useBuiltinTransports>false</useBuiltinTransports>
            <builtin>
              <discovery_config>
                <discoveryProtocol>SIMPLE</discoveryProtocol>
                <!-- A participant that stops announcing itself (a killed curbd) is removed after 1 s:
                     its clients then answer UNAVAILABLE at once, and a client of a partition with
                     another replica moves to it. -->
                <leaseDuration><sec>1</sec><nanosec>0</nanosec></leaseDuration>
                <leaseAnnouncement><sec>0</sec><nanosec>200000000</nanosec></leaseAnnouncement>
              </discovery_config>
              <initialPeersList>
                <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
              </initialPeersList>
            </builtin>
          </rtps>
        </participant>

        <!-- rt/curb/scene -->
        <data_writer profile_name="curb_scene_writer">
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
          </topic>
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>VOLATILE</kind></durability>
          </qos>
          <times>
            <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
          </times>
          <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
        </data_writer>
        <!-- rt/curb/scene: best effort, so that sensor-style best-effort publishers match too (a
             reliable writer matches a best-effort reader); latest wins, a lost scene is replaced by
             the next one rather than retransmitted (docs/service.md) -->
        <data_reader profile_name="curb_scene_reader">
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
          </topic>
          <qos>
            <reliability><kind>BEST_EFFORT</kind></reliability>
            <durability><kind>VOLATILE</kind></durability>
          </qos>
          <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
        </data_reader>
        <!-- rt/curb/drivable_area -->
        <data_writer profile_name="curb_drivable_area_writer">
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
          </topic>
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>TRANSIENT_LOCAL</kind></durability>
          </qos>
          <times>
            <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
          </times>
          <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
        </data_writer>
        <!-- rt/curb/drivable_area -->
        <data_reader profile_name="curb_drivable_area_reader">
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
          </topic>
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>TRANSIENT_LOCAL</kind></durability>
          </qos>
          <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
        </data_reader>
        <!-- rt/curb/drivable_area/grid (nav_msgs/OccupancyGrid, latched like Nav2's costmap) -->
        <data_writer profile_name="curb_drivable_area_grid_writer">
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
          </topic>
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>TRANSIENT_LOCAL</kind></durability>
          </qos>
          <times>
            <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
          </times>
          <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
        </data_writer>
        <!-- rt/curb/drivable_area/grid (nav_msgs/OccupancyGrid, latched like Nav2's costmap) -->
        <data_reader profile_name="curb_drivable_area_grid_reader">
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
          </topic>
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>TRANSIENT_LOCAL</kind></durability>
          </qos>
          <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
        </data_reader>
        <!-- rt/curb/health -->
        <data_writer profile_name="curb_health_writer">
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
          </topic>
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>TRANSIENT_LOCAL</kind></durability>
          </qos>
          <times>
            <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
          </times>
          <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
        </data_writer>
        <!-- rt/curb/health -->
        <data_reader profile_name="curb_health_reader">
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
          </topic>
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>TRANSIENT_LOCAL</kind></durability>
          </qos>
          <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
        </data_reader>
        <!-- rt/diagnostics (ROS 2 /diagnostics): reliable, volatile, keep last 1, which ROS 2's
             diagnostic tools (reliable or best-effort subscriptions) match -->
        <data_writer profile_name="curb_diagnostics_writer">
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
          </topic>
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>VOLATILE</kind></durability>
          </qos>
          <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
        </data_writer>
        <data_reader profile_name="curb_diagnostics_reader">
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
          </topic>
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>VOLATILE</kind></durability>
          </qos>
          <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
        </data_reader>
        <!-- rq/curb/*Request -->
        <data_writer profile_name="curb_service_request_writer">
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
          </topic>
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>VOLATILE</kind></durability>
          </qos>
          <times>
            <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
          </times>
          <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
        </data_writer>
        <!-- rq/curb/*Request -->
        <data_reader profile_name="curb_service_request_reader">
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
          </topic>
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>VOLATILE</kind></durability>
          </qos>
          <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
        </data_reader>
        <!-- rr/curb/*Reply -->
        <data_writer profile_name="curb_service_reply_writer">
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
          </topic>
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>VOLATILE</kind></durability>
          </qos>
          <times>
            <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
          </times>
          <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
        </data_writer>
        <!-- rr/curb/*Reply -->
        <data_reader profile_name="curb_service_reply_reader">
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
          </topic>
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>VOLATILE</kind></durability>
          </qos>
          <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
        </data_reader>
      </profiles>
    </dds>
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: curbd-fleet-a
  labels: {app: curbd, partition: fleet_a}
spec:
  replicas: 2
  selector:
    matchLabels: {app: curbd, partition: fleet_a}
  template:
    metadata:
      labels: {app: curbd, partition: fleet_a}
    spec:
      securityContext:
        runAsNonRoot: true
      containers:
        - name: curbd
          image: curb:latest
          command: ["curbd", "--config", "/etc/curb/curbd.yaml", "--partition", "fleet_a",
                    "--profile", "/etc/curb/fastdds_discovery_client.xml"]
          env:
            - name: ROS_DISCOVERY_SERVER
              value: "curb-discovery:11811"
            - name: CURB_DATA_DIR
              value: /opt/curb/share/curb
          volumeMounts:
            - {name: config, mountPath: /etc/curb, readOnly: true}
          readinessProbe:
            exec:
              command: ["curb", "health", "--config", "/etc/curb/curbd.yaml", "--partition", "fleet_a",
                        "--profile", "/etc/curb/fastdds_discovery_client.xml", "--wait", "5"]
            initialDelaySeconds: 10
            periodSeconds: 10
            timeoutSeconds: 8
          livenessProbe:
            exec:
              command: ["curb", "health", "--config", "/etc/curb/curbd.yaml", "--partition", "fleet_a",
                        "--profile", "/etc/curb/fastdds_discovery_client.xml", "--wait", "5",
                        "--max-age-s", "10"]
            initialDelaySeconds: 60
            periodSeconds: 20
            timeoutSeconds: 8
            failureThreshold: 3
          resources:
            requests: {cpu: "2", memory: 256Mi}
            limits: {cpu: "2", memory: 512Mi}
      volumes:
        - name: config
          configMap: {name: curbd-config}
