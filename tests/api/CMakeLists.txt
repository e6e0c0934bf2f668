grainflow_add_gtest(NAME test_api LABEL unit
  SOURCES test_parameters.cpp test_spec_io.cpp test_validation.cpp test_presets.cpp test_schema.cpp
          test_hash.cpp test_sha256.cpp test_json_input.cpp test_estimate_limits.cpp test_sweep_fit.cpp
  LIBS grainflow_api)
