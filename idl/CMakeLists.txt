# DDS interface definitions (curb_msgs) and the one conversion layer between them and Curb's
# domain types.
#
# Single source of truth: the ROS 2 interface files idl/curb_msgs/{msg,srv}/*.{msg,srv} (a ROS 2
# workspace builds idl/curb_msgs as is) and the upstream ROS types Curb puts on the wire
# (idl/ros/<pkg>/msg/*.msg). At build time:
#   .msg/.srv --curb_msg2idl--> ROS-style DDS IDL (module <pkg>::msg::dds_, struct <Name>_)
#             --fastddsgen (no -typeobject)--> C++ types + PubSubTypes (library curb::msgs)
# The Cyclone DDS interop test runs idlc on the same generated IDL (CURB_MSGS_IDL_DIR).

add_executable(curb_msg2idl tools/msg2idl.cpp)
target_link_libraries(curb_msg2idl PRIVATE curb_warnings)

find_program(FASTDDSGEN_EXECUTABLE fastddsgen REQUIRED)

set(CURB_MSGS_IDL_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen/idl CACHE INTERNAL "Generated ROS-style IDL of curb_msgs")
set(CURB_MSGS_CPP_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen/cpp)
set(CURB_MSGS_IDL_FILES "" CACHE INTERNAL "")
set(curb_msgs_generated_sources "")
set(curb_msgs_idl_files "")

# curb_msgs_interface(<pkg> <msg|srv> <Name> <source file> [DEPENDS <pkg/kind/Name>...])
# Generates <pkg>/<kind>/<Name>.idl and its fastddsgen C++ files. DEPENDS lists the interfaces
# the definition refers to (their IDL must exist before fastddsgen runs).
function(curb_msgs_interface pkg kind name source)
  cmake_parse_arguments(ARG "" "" "DEPENDS" ${ARGN})
  set(idl ${CURB_MSGS_IDL_DIR}/${pkg}/${kind}/${name}.idl)
  add_custom_command(
    OUTPUT ${idl}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CURB_MSGS_IDL_DIR}/${pkg}/${kind}
    COMMAND $<TARGET_FILE:curb_msg2idl> ${pkg} ${source} ${idl}
    DEPENDS curb_msg2idl ${source}
    COMMENT "curb_msg2idl ${pkg}/${kind}/${name}"
    VERBATIM)
  set(dep_idls "")
  foreach(dep ${ARG_DEPENDS})
    list(APPEND dep_idls ${CURB_MSGS_IDL_DIR}/${dep}.idl)
  endforeach()
  set(out_dir ${CURB_MSGS_CPP_DIR}/${pkg}/${kind})
  # fastddsgen also regenerates every included IDL next to its output: run it in a private
  # directory and copy only this interface's four files, so parallel commands never write the
  # same file.
  set(tmp_dir ${CMAKE_CURRENT_BINARY_DIR}/gen/tmp/${pkg}_${kind}_${name})
  set(outputs ${out_dir}/${name}.h ${out_dir}/${name}.cxx
              ${out_dir}/${name}PubSubTypes.h ${out_dir}/${name}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${tmp_dir}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${tmp_dir} ${out_dir}
    COMMAND ${FASTDDSGEN_EXECUTABLE} -replace -cs -d ${tmp_dir} -I ${CURB_MSGS_IDL_DIR} ${idl}
    COMMAND ${CMAKE_COMMAND} -E copy ${tmp_dir}/${name}.h ${tmp_dir}/${name}.cxx
            ${tmp_dir}/${name}PubSubTypes.h ${tmp_dir}/${name}PubSubTypes.cxx ${out_dir}
    DEPENDS ${idl} ${dep_idls}
    COMMENT "fastddsgen ${pkg}/${kind}/${name}"
    VERBATIM)
  set(curb_msgs_generated_sources ${curb_msgs_generated_sources} ${out_dir}/${name}.cxx
      ${out_dir}/${name}PubSubTypes.cxx PARENT_SCOPE)
  set(curb_msgs_idl_files ${curb_msgs_idl_files} ${idl} PARENT_SCOPE)
endfunction()

set(ROS ${CMAKE_CURRENT_SOURCE_DIR}/ros)
set(CM ${CMAKE_CURRENT_SOURCE_DIR}/curb_msgs)
curb_msgs_interface(builtin_interfaces msg Time ${ROS}/builtin_interfaces/msg/Time.msg)
curb_msgs_interface(std_msgs msg Header ${ROS}/std_msgs/msg/Header.msg DEPENDS builtin_interfaces/msg/Time)
curb_msgs_interface(geometry_msgs msg Point ${ROS}/geometry_msgs/msg/Point.msg)
curb_msgs_interface(geometry_msgs msg Quaternion ${ROS}/geometry_msgs/msg/Quaternion.msg)
curb_msgs_interface(geometry_msgs msg Pose ${ROS}/geometry_msgs/msg/Pose.msg
                    DEPENDS geometry_msgs/msg/Point geometry_msgs/msg/Quaternion)
curb_msgs_interface(nav_msgs msg MapMetaData ${ROS}/nav_msgs/msg/MapMetaData.msg
                    DEPENDS builtin_interfaces/msg/Time geometry_msgs/msg/Pose geometry_msgs/msg/Point
                            geometry_msgs/msg/Quaternion)
curb_msgs_interface(nav_msgs msg OccupancyGrid ${ROS}/nav_msgs/msg/OccupancyGrid.msg
                    DEPENDS std_msgs/msg/Header nav_msgs/msg/MapMetaData builtin_interfaces/msg/Time
                            geometry_msgs/msg/Pose geometry_msgs/msg/Point geometry_msgs/msg/Quaternion)
curb_msgs_interface(diagnostic_msgs msg KeyValue ${ROS}/diagnostic_msgs/msg/KeyValue.msg)
curb_msgs_interface(diagnostic_msgs msg DiagnosticStatus ${ROS}/diagnostic_msgs/msg/DiagnosticStatus.msg
                    DEPENDS diagnostic_msgs/msg/KeyValue)
curb_msgs_interface(diagnostic_msgs msg DiagnosticArray ${ROS}/diagnostic_msgs/msg/DiagnosticArray.msg
                    DEPENDS std_msgs/msg/Header builtin_interfaces/msg/Time diagnostic_msgs/msg/DiagnosticStatus
                            diagnostic_msgs/msg/KeyValue)

curb_msgs_interface(curb_msgs msg Point2 ${CM}/msg/Point2.msg)
curb_msgs_interface(curb_msgs msg TrajectoryPoint ${CM}/msg/TrajectoryPoint.msg)
curb_msgs_interface(curb_msgs msg Trajectory ${CM}/msg/Trajectory.msg DEPENDS curb_msgs/msg/TrajectoryPoint)
curb_msgs_interface(curb_msgs msg ObjectState ${CM}/msg/ObjectState.msg DEPENDS curb_msgs/msg/TrajectoryPoint)
curb_msgs_interface(curb_msgs msg LaneMarking ${CM}/msg/LaneMarking.msg DEPENDS curb_msgs/msg/Point2)
curb_msgs_interface(curb_msgs msg RoadGeometry ${CM}/msg/RoadGeometry.msg
                    DEPENDS curb_msgs/msg/Point2 curb_msgs/msg/LaneMarking)
set(scene_deps std_msgs/msg/Header builtin_interfaces/msg/Time curb_msgs/msg/ObjectState
               curb_msgs/msg/TrajectoryPoint curb_msgs/msg/RoadGeometry curb_msgs/msg/Point2
               curb_msgs/msg/LaneMarking)
curb_msgs_interface(curb_msgs msg Scene ${CM}/msg/Scene.msg DEPENDS ${scene_deps})
curb_msgs_interface(curb_msgs msg MaskSlice ${CM}/msg/MaskSlice.msg)
curb_msgs_interface(curb_msgs msg DrivableArea ${CM}/msg/DrivableArea.msg
                    DEPENDS std_msgs/msg/Header builtin_interfaces/msg/Time curb_msgs/msg/MaskSlice)
curb_msgs_interface(curb_msgs msg Status ${CM}/msg/Status.msg)
curb_msgs_interface(curb_msgs msg Verdict ${CM}/msg/Verdict.msg)
curb_msgs_interface(curb_msgs msg Health ${CM}/msg/Health.msg
                    DEPENDS std_msgs/msg/Header builtin_interfaces/msg/Time)
curb_msgs_interface(curb_msgs srv CheckTrajectories ${CM}/srv/CheckTrajectories.srv
                    DEPENDS curb_msgs/msg/Scene ${scene_deps} curb_msgs/msg/Trajectory curb_msgs/msg/Status
                            curb_msgs/msg/Verdict)
curb_msgs_interface(curb_msgs srv GetDrivableArea ${CM}/srv/GetDrivableArea.srv
                    DEPENDS curb_msgs/msg/Scene ${scene_deps} curb_msgs/msg/Status curb_msgs/msg/DrivableArea
                            curb_msgs/msg/MaskSlice)
set(CURB_MSGS_IDL_FILES ${curb_msgs_idl_files} CACHE INTERNAL "Generated ROS-style IDL files of curb_msgs")

# Generated code is compiled without Curb's warnings.
add_library(curb_msgs_types OBJECT ${curb_msgs_generated_sources})
target_include_directories(curb_msgs_types PUBLIC ${CURB_MSGS_CPP_DIR})
target_link_libraries(curb_msgs_types PUBLIC fastcdr fastrtps)
# The IDL files are generated by their own target first (the Makefile generator would otherwise
# run a shared custom command from two targets at once).
add_custom_target(curb_msgs_idl DEPENDS ${curb_msgs_idl_files})
add_dependencies(curb_msgs_types curb_msgs_idl)

# curb::msgs: the generated types, the conversion layer to and from Curb's domain types, and the
# wire conventions (names, QoS, participant set-up, request-reply). Private to client/client
# and server/: no public header of the SDK includes it.
curb_add_library(NAME msgs PRIVATE_HEADERS SOURCES
  src/convert.cpp
  src/wire.cpp
  src/participant.cpp
  src/cdr_preflight.cpp
  src/sample_decoder.cpp
  src/service.cpp
  src/service_mapping.cpp
  src/replica_choice.cpp
  src/diagnostics.cpp
  src/ros_graph.cpp
  src/occupancy_grid.cpp
  $<TARGET_OBJECTS:curb_msgs_types>)
target_include_directories(curb_msgs PUBLIC $<BUILD_INTERFACE:${CURB_MSGS_CPP_DIR}>)
target_link_libraries(curb_msgs PUBLIC curb::core fastcdr fastrtps Threads::Threads)
