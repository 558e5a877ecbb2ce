# The dependency direction, enforced by the build: each library's include root is visible only to
# the targets that link it (docs/architecture.md). Each case below is an object library outside
# `all` whose one source includes a header against the direction; its test builds it and passes
# only when the compiler reports exactly that header missing. The positive control (an allowed
# include) must build, so the harness itself is shown to work.

# curb_layering_case(<name> <header> <libs...>)
function(curb_layering_case name header)
  add_library(curb_layering_${name} OBJECT EXCLUDE_FROM_ALL ${name}.cpp)
  target_link_libraries(curb_layering_${name} PRIVATE ${ARGN})
  add_test(NAME Layering.${name}
           COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target curb_layering_${name})
  string(REPLACE "." "\\." header_regex "${header}")
  set_tests_properties(Layering.${name} PROPERTIES LABELS unit
                       PASS_REGULAR_EXPRESSION "${header_regex}: No such file or directory")
endfunction()

curb_layering_case(core_includes_planner curb/planner/constraint_oracle.hpp curb::core)
curb_layering_case(msgs_includes_planner curb/planner/constraint_oracle.hpp curb::msgs)
curb_layering_case(road_includes_data curb/data/recording.hpp curb::road)
curb_layering_case(planner_includes_client curb/client/client.hpp curb::planner)
if(CURB_BUILD_SERVER)
  curb_layering_case(client_includes_model curb/model/learned_oracle.hpp curb::client)
  curb_layering_case(serving_includes_learning curb/learning/trainers.hpp curb::serving curb::dds)
endif()

add_library(curb_layering_allowed_planner_includes_road OBJECT EXCLUDE_FROM_ALL allowed_planner_includes_road.cpp)
target_link_libraries(curb_layering_allowed_planner_includes_road PRIVATE curb::planner)
add_test(NAME Layering.allowed_planner_includes_road
         COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target curb_layering_allowed_planner_includes_road)
set_tests_properties(Layering.allowed_planner_includes_road PROPERTIES LABELS unit)

# Training code is never linked into curbd: no symbol of curb::learning in its binary (the
# positive control: the curb tool, which links curb::learning, has them).
if(CURB_BUILD_SERVER)
  add_test(NAME Layering.curbd_has_no_learning_code
           COMMAND sh -c "nm -C \"$1\" | grep -c 'curb::learning::' | grep -qx 0 && nm -C \"$2\" | grep -q 'curb::learning::'"
                   layering $<TARGET_FILE:curbd> $<TARGET_FILE:curb>)
  set_tests_properties(Layering.curbd_has_no_learning_code PROPERTIES LABELS unit)
endif()
