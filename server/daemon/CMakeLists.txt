# curbd: the constraint server. Links serving/dds (and through them grid, model, planner), never
# curb::learning.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_executable(curbd src/main.cpp)
target_link_libraries(curbd PRIVATE curb::serving curb::dds PkgConfig::SYSTEMD curb_warnings)
install(TARGETS curbd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
