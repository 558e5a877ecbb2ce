# unit tests: learning (beta schedule, configs, model directory, training steps and oracles on real grids,
# resuming `curb train` from its checkpoints)
curb_add_gtest(NAME curb_unit_learning
               SOURCES beta_schedule_test.cpp model_dir_test.cpp learning_real_data_test.cpp shipped_model_test.cpp
                       evaluation_test.cpp threshold_sweep_test.cpp calibration_test.cpp hindsight_oracle_test.cpp
                       training_resume_test.cpp
                       distillation_test.cpp
               LIBS curb::learning curb::model yaml-cpp LABELS unit)
