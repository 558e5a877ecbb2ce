# The curbd image: Debian 12, packages through deploy/install-deps.sh (the one place that installs
# them), built in one stage, run in another that holds only the installed tree and its run-time
# libraries. Build from the repository root:
#   docker build -f deploy/docker/Dockerfile -t curb .
# Run one curbd (the shipped config: learned_distilled on models/default, Fast DDS profile for a fleet,
# discovery servers from ROS_DISCOVERY_SERVER):
#   docker run -e ROS_DISCOVERY_SERVER=ds-host:11811 curb curbd --partition fleet_a
# deploy/docker/compose.yaml runs a discovery server, two replicas and the example planner.
# DeploymentFiles (tests/integration) checks that the paths, flags and commands named here exist.

FROM debian:12 AS build
WORKDIR /src
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN bash deploy/install-deps.sh
COPY . .
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCURB_BUILD_TESTS=OFF \
 && cmake --build /build \
 && cmake --install /build --prefix /opt/curb \
 && cmake -S client/examples/standalone -B /build-planner -G Ninja -DCMAKE_BUILD_TYPE=Release \
          -DCMAKE_PREFIX_PATH=/opt/curb \
 && cmake --build /build-planner \
 && install -m 0755 /build-planner/planner /opt/curb/bin/curb_example_planner \
 && rm -rf /opt/curb/include /opt/curb/lib/cmake

FROM debian:12-slim AS runtime
COPY deploy/install-deps.sh /tmp/install-deps.sh
RUN bash /tmp/install-deps.sh --runtime && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh
COPY --from=build /opt/curb /opt/curb
RUN useradd --system --no-create-home --shell /usr/sbin/nologin curb
USER curb
WORKDIR /opt/curb
ENV PATH=/opt/curb/bin:$PATH \
    OPENBLAS_NUM_THREADS=1
# curbd answers on DDS only: the health check asks it over DDS (exit 0 only when it serves).
HEALTHCHECK --interval=10s --timeout=8s --start-period=60s --retries=3 \
  CMD ["curb", "health", "--profile", "/opt/curb/share/curb/config/fastdds_discovery_client.xml", "--wait", "5"]
CMD ["curbd", "--profile", "/opt/curb/share/curb/config/fastdds_discovery_client.xml"]
