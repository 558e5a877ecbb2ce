# libFuzzer targets (GitHub issue 15, "Hostile input, fuzzed"): one per entry point of hostile
# bytes. Built only with -DCURB_BUILD_FUZZERS=ON by clang, in a build directory of its own whose
# CMAKE_CXX_FLAGS instrument every Curb library the targets link (deploy/fuzz.sh configures it):
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCURB_BUILD_FUZZERS=ON -DCURB_BUILD_TESTS=OFF \
#     -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined ..."
# Targets (bin/): curb_fuzz_ngsim, curb_fuzz_commonroad, curb_fuzz_config, curb_fuzz_model_metadata,
# curb_fuzz_model_dir (links libtorch), curb_fuzz_dds, curb_fuzz_dds_backend; curb_fuzz_make_corpus writes the
# binary seeds (tests/fuzz/make_corpus.sh). Seed corpora and dictionaries: corpus/, dict/.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "CURB_BUILD_FUZZERS needs clang (libFuzzer): configure with CC=clang CXX=clang++ "
                      "(deploy/fuzz.sh does)")
endif()
if(NOT CMAKE_CXX_FLAGS MATCHES "fuzzer-no-link")
  message(FATAL_ERROR "CURB_BUILD_FUZZERS: CMAKE_CXX_FLAGS must instrument the libraries "
                      "(-fsanitize=fuzzer-no-link,address,undefined); use deploy/fuzz.sh")
endif()
if(NOT CURB_BUILD_SERVER)
  message(FATAL_ERROR "CURB_BUILD_FUZZERS needs CURB_BUILD_SERVER=ON (config, grid and model loaders)")
endif()

set(CURB_FUZZ_SERVER_INCLUDES
  ${PROJECT_SOURCE_DIR}/server/grid/include
  ${PROJECT_SOURCE_DIR}/server/model/include
  ${PROJECT_SOURCE_DIR}/server/learning/include
  ${PROJECT_SOURCE_DIR}/server/serving/include)

# curb_add_fuzzer(NAME <name> SOURCES <files...> LIBS <targets...>)
function(curb_add_fuzzer)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LIBS} curb_warnings)
  target_link_options(${ARG_NAME} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${ARG_NAME} PRIVATE CURB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

# The two recording readers (curb::data).
curb_add_fuzzer(NAME curb_fuzz_ngsim SOURCES fuzz_ngsim.cpp LIBS curb::data)
curb_add_fuzzer(NAME curb_fuzz_commonroad SOURCES fuzz_commonroad.cpp LIBS curb::data)
target_include_directories(curb_fuzz_ngsim PRIVATE ${PROJECT_SOURCE_DIR}/client/data/src)
target_include_directories(curb_fuzz_commonroad PRIVATE ${PROJECT_SOURCE_DIR}/client/data/src)

# Every typed YAML config loader, dispatched on the first byte. The torch-free sources of the
# server libraries are compiled in directly, so that this target needs no libtorch.
curb_add_fuzzer(NAME curb_fuzz_config
  SOURCES fuzz_config.cpp
          ${PROJECT_SOURCE_DIR}/server/learning/src/train_config.cpp
          ${PROJECT_SOURCE_DIR}/server/learning/src/beta_schedule.cpp
          ${PROJECT_SOURCE_DIR}/server/model/src/network_config.cpp
          ${PROJECT_SOURCE_DIR}/server/serving/src/curbd_config.cpp
  LIBS curb::grid curb::planner curb::msgs curb::data curb::core yaml-cpp)
target_include_directories(curb_fuzz_config PRIVATE ${CURB_FUZZ_SERVER_INCLUDES})

# model.yaml (ReadModelMetadata + CheckCompatible), torch-free likewise.
curb_add_fuzzer(NAME curb_fuzz_model_metadata
  SOURCES fuzz_model_metadata.cpp
          ${PROJECT_SOURCE_DIR}/server/model/src/model_metadata.cpp
          ${PROJECT_SOURCE_DIR}/server/model/src/network_config.cpp
  LIBS curb::grid curb::core yaml-cpp)
target_include_directories(curb_fuzz_model_metadata PRIVATE ${CURB_FUZZ_SERVER_INCLUDES})

# The model directory as curbd loads it (LoadLearnedOracle): model.yaml and corrupted weights.
# libtorch 1.13's headers do not compile with clang 14 in C++20 (std::vector<c10::IValue> of an
# incomplete type in ATen/core/List.h), so the two Curb sources that include <torch/torch.h>
# (networks.cpp, learned_oracle.cpp; and the small model writer of the corpus generator) are
# compiled by GCC, without instrumentation (like libtorch itself), and linked into the clang
# binaries; model_metadata.cpp and network_config.cpp (model.yaml, checksums, compatibility) are
# instrumented.
find_program(CURB_FUZZ_GXX NAMES g++ REQUIRED)
set(curb_fuzz_gcc_includes
  ${PROJECT_SOURCE_DIR}/client/core/include ${PROJECT_SOURCE_DIR}/client/road/include
  ${PROJECT_SOURCE_DIR}/client/data/include ${PROJECT_SOURCE_DIR}/client/planner/include ${CURB_FUZZ_SERVER_INCLUDES} ${PROJECT_SOURCE_DIR}/tests/unit/support
  ${TORCH_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS})
list(TRANSFORM curb_fuzz_gcc_includes PREPEND "-I")
# curb_fuzz_gcc_object(<var> <source>): compiles <source> with g++ (C++20, -O1 -g, libtorch's
# -D_GLIBCXX_USE_CXX11_ABI=1) and appends the object file to <var>.
function(curb_fuzz_gcc_object var source)
  get_filename_component(name ${source} NAME_WE)
  set(obj ${CMAKE_CURRENT_BINARY_DIR}/gcc/${name}.o)
  add_custom_command(OUTPUT ${obj}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/gcc
    COMMAND ${CMAKE_CXX_COMPILER_LAUNCHER} ${CURB_FUZZ_GXX} -std=c++20 -O1 -g1 -fPIC -fno-omit-frame-pointer
            ${TORCH_CXX_FLAGS} ${curb_fuzz_gcc_includes} -c ${source} -o ${obj}
    DEPENDS ${source}
    IMPLICIT_DEPENDS CXX ${source}
    COMMENT "g++ (libtorch, not instrumented) ${name}.cpp"
    VERBATIM)
  set(${var} ${${var}} ${obj} PARENT_SCOPE)
endfunction()
set(curb_fuzz_torch_objects "")
curb_fuzz_gcc_object(curb_fuzz_torch_objects ${PROJECT_SOURCE_DIR}/server/model/src/networks.cpp)
curb_fuzz_gcc_object(curb_fuzz_torch_objects ${PROJECT_SOURCE_DIR}/server/model/src/learned_oracle.cpp)
curb_add_fuzzer(NAME curb_fuzz_model_dir
  SOURCES fuzz_model_dir.cpp
          ${PROJECT_SOURCE_DIR}/server/model/src/model_metadata.cpp
          ${PROJECT_SOURCE_DIR}/server/model/src/network_config.cpp
          ${curb_fuzz_torch_objects}
  LIBS curb::grid curb::planner curb::road curb::core yaml-cpp ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
target_include_directories(curb_fuzz_model_dir PRIVATE ${CURB_FUZZ_SERVER_INCLUDES})

# Raw CDR samples of every inbound endpoint: DecodeSample, FromWire, ValidateScene, RoadModel::Create.
curb_add_fuzzer(NAME curb_fuzz_dds SOURCES fuzz_dds.cpp LIBS curb::msgs curb::planner curb::road)
# The same, and the rule-based backend on every accepted scene (seeds: corpus/dds).
curb_add_fuzzer(NAME curb_fuzz_dds_backend SOURCES fuzz_dds.cpp LIBS curb::msgs curb::planner curb::road)
target_compile_definitions(curb_fuzz_dds_backend PRIVATE CURB_FUZZ_DDS_BACKEND=1)

# Writes the binary seeds (real serialized samples of every endpoint from NGSIM scenes, the small
# model directory and its seeds); tests/fuzz/make_corpus.sh runs it. Not a fuzzer (own main).
set(curb_fuzz_small_model_objects "")
curb_fuzz_gcc_object(curb_fuzz_small_model_objects ${CMAKE_CURRENT_SOURCE_DIR}/small_model.cpp)
add_executable(curb_fuzz_make_corpus make_corpus.cpp
  ${PROJECT_SOURCE_DIR}/server/model/src/model_metadata.cpp
  ${PROJECT_SOURCE_DIR}/server/model/src/network_config.cpp
  ${curb_fuzz_torch_objects} ${curb_fuzz_small_model_objects})
target_include_directories(curb_fuzz_make_corpus PRIVATE ${CURB_FUZZ_SERVER_INCLUDES})
target_link_libraries(curb_fuzz_make_corpus PRIVATE curb::msgs curb::grid curb::planner curb::data curb::road
                      curb::core yaml-cpp ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS} curb_warnings)
target_compile_definitions(curb_fuzz_make_corpus PRIVATE CURB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
