# curbd: the constraint server. Links grid/model/dds/planner, never curb::learning.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

curb_add_server_library(NAME daemon SOURCES src/curbd_config.cpp src/backends.cpp)
target_link_libraries(curb_daemon PUBLIC curb::core curb::msgs curb::planner curb::model)

add_executable(curbd src/main.cpp)
target_link_libraries(curbd PRIVATE curb::daemon curb::dds PkgConfig::SYSTEMD curb_warnings)
install(TARGETS curbd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
