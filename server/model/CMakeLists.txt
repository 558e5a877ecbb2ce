# curb::model: network definitions, model directory I/O and the in-process learned oracles.
# Linked into curbd: no training code here (that lives in curb::learning).
curb_add_server_library(NAME model SOURCES
  src/network_config.cpp
  src/model_metadata.cpp
  src/networks.cpp
  src/learned_oracle.cpp
)
target_link_libraries(curb_model PUBLIC curb::core curb::grid curb::planner ${TORCH_LIBRARIES} PRIVATE yaml-cpp ${CMAKE_DL_LIBS})
