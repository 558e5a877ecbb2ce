# Integration tests: curbd as a child process, real DDS traffic on loopback
# (config/fastdds_loopback.xml), one domain id per test.
add_library(curb_test_support STATIC curbd_process.cpp)
target_include_directories(curb_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(curb_test_support PUBLIC curb::core curb::data curb::planner curb::road)
target_compile_definitions(curb_test_support PRIVATE
  CURB_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CURB_BINARY_DIR="${PROJECT_BINARY_DIR}")

curb_add_gtest(NAME curb_integration_service SOURCES service_test.cpp
               LIBS curb_test_support curb::client curb::msgs curb::planner LABELS integration)
add_dependencies(curb_integration_service curbd)

# Malformed bytes from a raw writer on every topic curbd and the client read.
curb_add_gtest(NAME curb_integration_hostile SOURCES hostile_input_test.cpp
               LIBS curb_test_support curb::client curb::msgs curb::planner LABELS integration)
add_dependencies(curb_integration_hostile curbd)

# Faults with real processes: SIGKILL/SIGSTOP of curbd under load, killed clients, a requester
# that never reads, start-up faults.
curb_add_gtest(NAME curb_integration_faults SOURCES fault_test.cpp
               LIBS curb_test_support curb::client curb::msgs curb::planner LABELS integration)
add_dependencies(curb_integration_faults curbd curb)

# Atomic writes: curb calibrate killed at many moments, the model directory loaded afterwards.
curb_add_gtest(NAME curb_integration_atomic SOURCES atomic_write_test.cpp
               LIBS curb::model LABELS integration)
add_dependencies(curb_integration_atomic curb)

# find_package(curb) from an install prefix: a separate planner project built and run against the
# installed curbd, which finds its config, model and profiles under <prefix>/share/curb from any
# working directory; the installed systemd unit passes `systemd-analyze verify`; `curb health`
# (needs the whole tree built, as after deploy/build.sh).
add_test(NAME curb_integration_install
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} 121)
set_tests_properties(curb_integration_install PROPERTIES LABELS integration TIMEOUT 300)

curb_add_gtest(NAME curb_integration_cli SOURCES cli_test.cpp
               LIBS curb_test_support curb::planner curb::data LABELS integration)
add_dependencies(curb_integration_cli curbd curb)

curb_add_gtest(NAME curb_integration_learned SOURCES learned_service_test.cpp
               LIBS curb_test_support curb::client curb::model LABELS integration)
add_dependencies(curb_integration_learned curbd curb)

# DDS Security (docs/security.md): the PKI of deploy/security/make-pki.sh (made into build/pki/ by
# the test itself) and config/fastdds_secure_loopback.xml; authorised, read-only, plain, intruder
# and rogue participants; a capture of lo (AF_PACKET, CAP_NET_RAW) and the cost of security.
# ctest -R Secur
curb_add_gtest(NAME curb_integration_security
               SOURCES security_test_support.cpp security_profiles_test.cpp security_roles_test.cpp
                       security_wire_test.cpp
               LIBS curb_test_support curb::client curb::msgs curb::planner tinyxml2::tinyxml2
               LABELS integration)
add_dependencies(curb_integration_security curbd)

# A requester written like rmw_fastrtps (two clients in one participant, the reply reader's GUID
# in related_sample_identity) against curbd.
curb_add_gtest(NAME curb_integration_rmw_requester SOURCES rmw_fastrtps_requester_test.cpp
               LIBS curb_test_support curb::msgs curb::planner LABELS integration)
add_dependencies(curb_integration_rmw_requester curbd)

# curbd in the ROS 2 graph (ros_discovery_info, read by a plain Fast DDS reader).
curb_add_gtest(NAME curb_integration_ros_graph SOURCES ros_graph_test.cpp
               LIBS curb_test_support curb::msgs LABELS integration)
add_dependencies(curb_integration_ros_graph curbd)

# curbd under systemd's notify protocol: READY=1, watchdog pings, STOPPING=1 (the test is systemd).
curb_add_gtest(NAME curb_integration_systemd SOURCES systemd_notify_test.cpp
               LIBS curb_test_support LABELS integration)
add_dependencies(curb_integration_systemd curbd)

# Deployment shapes on loopback: curbd replicas in different DDS partitions of one domain, replicas
# sharing one partition's clients (and their failover), the local shared-memory profile.
curb_add_gtest(NAME curb_integration_deployment SOURCES deployment_test.cpp
               LIBS curb_test_support curb::client curb::planner curb::road LABELS integration)
add_dependencies(curb_integration_deployment curbd)

# A fleet across network namespaces (198.18.0.0/24, multicast off): two Fast DDS Discovery
# Servers, curbd replicas in two partitions, clients on hosts of their own (root only; skipped
# otherwise).
add_test(NAME curb_integration_fleet_netns
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fleet_netns_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} 142)
set_tests_properties(curb_integration_fleet_netns PROPERTIES LABELS integration TIMEOUT 240 SKIP_RETURN_CODE 77)

# The deployment files (Dockerfile, compose, Kubernetes manifests, systemd unit) against the code:
# programs, flags, installed paths, the ConfigMap's copies of the shipped files, the runtime
# packages (no container engine runs here).
add_test(NAME DeploymentFiles
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/deployment_files_test.py ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR}
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(DeploymentFiles PROPERTIES LABELS integration TIMEOUT 120)

# curbd's grids read as Nav2's static layer reads a map, on real scenes.
curb_add_gtest(NAME curb_integration_nav2_grid SOURCES nav2_grid_test.cpp
               LIBS curb_test_support curb::client curb::msgs curb::road LABELS integration)
add_dependencies(curb_integration_nav2_grid curbd)
