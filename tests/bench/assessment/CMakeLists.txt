# Evaluation of the feel-and-appearance assessment on visits of the simulated world
# (docs/assessment-results.md). Links the sim world, the arm's sampler and the scheduler's water
# balance read-only. Run: iwm_assessment_bench --md out.md --png out.png
if(TARGET iwm_assessment_bench)
  return()
endif()
if(NOT TARGET iwm_sim_core OR NOT TARGET iwm_arm_core OR NOT TARGET iwm_scheduler_core)
  message(STATUS "iwm_assessment_bench needs the sim, arm and scheduler services: skipped")
  return()
endif()
add_executable(iwm_assessment_bench assessment_bench.cpp world_visits.cpp)
target_link_libraries(iwm_assessment_bench PRIVATE iwm_probe_core iwm_assessment iwm_sim_core
                                                   iwm_arm_core iwm_scheduler_core CLI11::CLI11
                                                   ${OpenCV_LIBS})
target_include_directories(iwm_assessment_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
iwm_target_defaults(iwm_assessment_bench)
# A quick smoke run as a test (48 visits, no files).
add_test(NAME iwm_assessment_bench_smoke COMMAND iwm_assessment_bench --quick)
set_tests_properties(iwm_assessment_bench_smoke PROPERTIES LABELS bench)
