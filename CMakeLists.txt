cmake_minimum_required(VERSION 3.25)
project(curb VERSION 0.1.0 DESCRIPTION "Learned driving constraints served over DDS" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

option(CURB_BUILD_TESTS "Build the tests and benchmarks" ON)
option(CURB_BUILD_SERVER "Build the server side (grids, model, learning, curbd, curb CLI)" ON)
option(CURB_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz (clang; see deploy/fuzz.sh)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(CurbLibrary)

# Dependencies of the client SDK.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Threads REQUIRED)

# Warnings for Curb's own targets (not for generated code).
add_library(curb_warnings INTERFACE)
target_compile_options(curb_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)

add_subdirectory(idl)
add_subdirectory(client)
if(CURB_BUILD_SERVER)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
  find_package(Torch REQUIRED)
  add_subdirectory(server)
endif()

if(CURB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(CURB_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

# Installable package: find_package(curb) + target_link_libraries(planner PRIVATE curb::client)
include(CMakePackageConfigHelpers)
install(EXPORT curbTargets NAMESPACE curb:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/curb)
configure_package_config_file(cmake/curbConfig.cmake.in ${PROJECT_BINARY_DIR}/curbConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/curb)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/curbConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/curbConfig.cmake ${PROJECT_BINARY_DIR}/curbConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/curb)
install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/curb/config)
# The shipped model, which config/curbd.yaml serves (model_dir: models/default, resolved against
# <prefix>/share/curb by an installed curbd: curb/serving/install_paths.hpp); its figures stay out.
install(DIRECTORY models/default DESTINATION ${CMAKE_INSTALL_DATADIR}/curb/models PATTERN figures EXCLUDE)
# curbd's systemd unit (deploy/systemd/curbd.service.in) with the paths of the prefix installed
# to, which `cmake --install --prefix` knows only at install time.
install(CODE "
  set(CMAKE_INSTALL_FULL_BINDIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}\")
  set(CMAKE_INSTALL_FULL_LIBDIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}\")
  set(CURB_INSTALL_FULL_DATADIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/curb\")
  configure_file(\"${PROJECT_SOURCE_DIR}/deploy/systemd/curbd.service.in\"
                 \"${PROJECT_BINARY_DIR}/deploy/systemd/curbd.service\" @ONLY)
  file(INSTALL \"${PROJECT_BINARY_DIR}/deploy/systemd/curbd.service\"
       DESTINATION \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/systemd/system\")
")
