# unit tests: model (dense model's velocity bins and interpolation, its network paths, model.yaml)
curb_add_gtest(NAME curb_unit_model
               SOURCES dense_model_test.cpp learned_variant_test.cpp
               LIBS curb::model LABELS unit)
