# curb_add_library(NAME <name> SOURCES <files...> [PRIVATE_HEADERS])
# Declares the static library curb_<name> with the alias curb::<name>, Curb's warnings, and adds
# it to the installed export set. Its public include root is the calling folder's include/
# (client/<name>/include, idl/include): a target sees the headers of exactly the libraries it
# links, so an include against the dependency direction fails to compile. The headers are
# installed for planners unless PRIVATE_HEADERS is given (curb::msgs, whose headers carry
# generated DDS types).
function(curb_add_library)
  cmake_parse_arguments(ARG "PRIVATE_HEADERS" "NAME" "SOURCES" ${ARGN})
  set(target curb_${ARG_NAME})
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(curb::${ARG_NAME} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${ARG_NAME} OUTPUT_NAME curb_${ARG_NAME})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PRIVATE $<BUILD_INTERFACE:curb_warnings>)
  install(TARGETS ${target} EXPORT curbTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  if(NOT ARG_PRIVATE_HEADERS)
    install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/curb DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  endif()
endfunction()

# curb_add_server_library(NAME <name> SOURCES <files...>)
# A server-side library curb_<name> (alias curb::<name>), not installed for planners.
function(curb_add_server_library)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES" ${ARGN})
  set(target curb_${ARG_NAME})
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(curb::${ARG_NAME} ALIAS ${target})
  target_include_directories(${target} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${target} PRIVATE curb_warnings)
endfunction()

# curb_add_gtest(NAME <name> SOURCES <files...> LIBS <targets...> [LABELS <labels...>])
# A GoogleTest executable registered with CTest through gtest_discover_tests.
function(curb_add_gtest)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gmock GTest::gtest_main curb_warnings)
  target_compile_definitions(${ARG_NAME} PRIVATE
    CURB_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CURB_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set_target_properties(${ARG_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  gtest_discover_tests(${ARG_NAME} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS "${ARG_LABELS}")
endfunction()
