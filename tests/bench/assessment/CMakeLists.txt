# Evaluation of the feel-and-appearance assessment on seeded synthetic visits
# (docs/assessment-results.md). Run: iwm_assessment_bench --md out.md --png out.png
if(TARGET iwm_assessment_bench)
  return()
endif()
add_executable(iwm_assessment_bench assessment_bench.cpp)
target_link_libraries(iwm_assessment_bench PRIVATE iwm_probe_core iwm_assessment CLI11::CLI11
                                                   ${OpenCV_LIBS})
target_include_directories(iwm_assessment_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
iwm_target_defaults(iwm_assessment_bench)
# A quick smoke run as a test (few visits, no files).
add_test(NAME iwm_assessment_bench_smoke COMMAND iwm_assessment_bench --visits 200)
set_tests_properties(iwm_assessment_bench_smoke PROPERTIES LABELS bench)
