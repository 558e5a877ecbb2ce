# Unit tests of curbd's DDS side that need no participant (admission, compute cost, road model cache, worker pool).
curb_add_gtest(NAME curb_unit_dds SOURCES admission_test.cpp compute_cost_test.cpp road_cache_test.cpp worker_pool_test.cpp LIBS curb::dds LABELS unit)
