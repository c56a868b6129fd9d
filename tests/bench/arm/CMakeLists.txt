# One controller step (Google Benchmark) and the evaluation harness (paper experiment, stiffness
# sweep against a non-adaptive impedance controller, loop jitter of the service, plots).
add_executable(iwm_arm_step_bench arm_step_bench.cpp)
target_link_libraries(iwm_arm_step_bench PRIVATE iwm_arm_core benchmark::benchmark)
iwm_target_defaults(iwm_arm_step_bench)

add_executable(iwm_arm_eval arm_eval.cpp)
target_link_libraries(iwm_arm_eval PRIVATE iwm_arm_adapter iwm_plot)
iwm_target_defaults(iwm_arm_eval)
