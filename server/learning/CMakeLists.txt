# curb::learning: datasets, training loops, Algorithm 1, evaluation and figures.
# NEVER linked into curbd (only the curb tool, tests and benchmarks use it).
curb_add_server_library(NAME learning SOURCES
  src/beta_schedule.cpp
  src/train_config.cpp
  src/demo_store.cpp
  src/trainers.cpp
  src/training_common.cpp
  src/checkpoint.cpp
  src/algorithm1.cpp
  src/training_pipeline.cpp
  src/eval_common.cpp
  src/evaluation.cpp
  src/eval_details_csv.cpp
  src/eval_bootstrap.cpp
  src/eval_pooling.cpp
  src/eval_report_writers.cpp
  src/calibration.cpp
  src/distillation.cpp
  src/hindsight_oracle.cpp
  src/threshold_sweep.cpp
  src/figures.cpp
)
target_link_libraries(curb_learning
  PUBLIC curb::model curb::grid curb::planner curb::data curb::road curb::core
  PRIVATE yaml-cpp opencv_core opencv_imgproc)
