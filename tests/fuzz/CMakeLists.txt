# libFuzzer targets (clang only: `cmake --preset fuzz`); scripts/fuzz runs them.
foreach(name fuzz_sightings_csv fuzz_calibration_json fuzz_campaign_config fuzz_noise_profile
        fuzz_nmea fuzz_novatel fuzz_turntable_log fuzz_tpoint fuzz_plan_csv)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE tcal)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
