# Benchmarks: executables that PRINT numbers (not CTest tests), built into build/bin.
# curb_add_bench(NAME <name> SOURCES <files...> LIBS <targets...>)
function(curb_add_bench)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LIBS} curb_warnings)
  target_compile_definitions(${ARG_NAME} PRIVATE CURB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${ARG_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endfunction()

# Grid encoding throughput on one thread, against a memset of the same bytes.
curb_add_bench(NAME curb_bench_grid SOURCES grid_bench.cpp LIBS curb::grid curb::data)

# Planner: candidate generation, rule-based Check / DrivableArea and Plan time per real scene.
curb_add_bench(NAME curb_bench_planner SOURCES planner_bench.cpp LIBS curb::planner curb::data)

# curbd over DDS on loopback: check round trip per backend paired with the same computation
# in-process (the backend built by curb::serving as curbd builds it), scene-to-mask latency idle and
# under load, sustained mask rate, and a raw Fast DDS ping-pong of the same bytes and QoS.
curb_add_bench(NAME curb_bench_service
               SOURCES service_bench.cpp service_bench_support.cpp latency_stats.cpp service_bench_ping_pong.cpp service_bench_steps.cpp
                       service_bench_backend.cpp service_bench_plan.cpp
               LIBS curb_test_support curb::client curb::serving curb::msgs fastrtps)
add_dependencies(curb_bench_service curbd)

# Learned models: g / dense inference (network only and through the oracles), VAE training speed.
curb_add_bench(NAME curb_bench_learning SOURCES learning_bench.cpp LIBS curb::learning curb::model)

# curbd under load (32 clients back to back: admitted latency, shedding, deadlines, RSS, health
# counters), a soak (--soak-minutes), and the cost of DDS Security on vs off (GitHub issue 15).
curb_add_bench(NAME curb_bench_load SOURCES load_bench.cpp load_bench_support.cpp load_bench_parts.cpp latency_stats.cpp
               LIBS curb_test_support curb::client curb::serving)
add_dependencies(curb_bench_load curbd)

# Scale-out: 1, 2 and 4 curbd replicas of one partition behind one Fast DDS Discovery Server, 16
# clients (GitHub issue 18).
curb_add_bench(NAME curb_bench_fleet SOURCES fleet_bench.cpp load_bench_support.cpp latency_stats.cpp
               LIBS curb_test_support curb::client curb::serving)
add_dependencies(curb_bench_fleet curbd)
