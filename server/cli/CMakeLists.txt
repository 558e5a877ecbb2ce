# The curb command-line tool. Each subcommand lives in its own cmd_*.cpp file.
add_executable(curb
  main.cpp
  args.cpp
  cmd_stats.cpp
  cmd_render.cpp
  cmd_train.cpp
  cmd_eval.cpp
  cmd_distill.cpp
  cmd_figures.cpp
  cmd_replay.cpp
  cmd_query.cpp
  cmd_check.cpp
  cmd_health.cpp
  dds_options.cpp
)
target_include_directories(curb PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(curb PRIVATE curb::core curb::data curb::grid curb::learning curb_warnings)
# replay, query, check, health: talk to curbd through the client library.
target_link_libraries(curb PRIVATE curb::client curb::serving curb::planner)
install(TARGETS curb RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
