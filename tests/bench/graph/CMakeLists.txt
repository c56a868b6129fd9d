# The whole graph against the world's truth (docs/graph-eval.md): iwm_graph_eval listens to
# SoilAssessment and SimTruth over DDS; run_graph_eval.sh runs a graph around it.
# The scoring itself is iwm/scheduler/truth_score.hpp (simulate-season scores with it too).
add_executable(iwm_graph_eval graph_eval.cpp)
target_link_libraries(iwm_graph_eval PRIVATE iwm_scheduler_core iwm_dds iwm_plot CLI11::CLI11
                                             nlohmann_json::nlohmann_json)
iwm_target_defaults(iwm_graph_eval)
