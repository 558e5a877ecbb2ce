# A small fleet on one machine: a Fast DDS Discovery Server, curbd replicas in two partitions and
# the example planner (client/examples/standalone) of partition fleet_a, all discovering each other
# through the server (no multicast). From the repository root:
#   docker compose -f deploy/docker/compose.yaml up --build
# DeploymentFiles (tests/integration) checks that the paths, flags and commands named here exist.
name: curb

x-curb: &curb
  image: curb
  build:
    context: ../..
    dockerfile: deploy/docker/Dockerfile
  environment:
    ROS_DISCOVERY_SERVER: "discovery:11811"
  depends_on:
    - discovery

services:
  discovery:
    image: curb
    build:
      context: ../..
      dockerfile: deploy/docker/Dockerfile
    command: ["fastdds", "discovery", "-i", "0", "-l", "0.0.0.0", "-p", "11811"]
    healthcheck:
      disable: true

  curbd-a:
    <<: *curb
    command: ["curbd", "--partition", "fleet_a",
              "--profile", "/opt/curb/share/curb/config/fastdds_discovery_client.xml"]

  curbd-b:
    <<: *curb
    command: ["curbd", "--partition", "fleet_b",
              "--profile", "/opt/curb/share/curb/config/fastdds_discovery_client.xml"]

  planner:
    <<: *curb
    command: ["curb_example_planner", "--partition", "fleet_a",
              "--profile", "/opt/curb/share/curb/config/fastdds_discovery_client.xml"]
    depends_on:
      - curbd-a
    healthcheck:
      disable: true
    restart: "no"
