# The whole graph against the world's truth (docs/graph-eval.md): iwm_graph_eval listens to
# SoilAssessment and SimTruth over DDS; run_graph_eval.sh runs a graph around it.
add_library(iwm_graph_score STATIC score.cpp)
target_include_directories(iwm_graph_score PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
iwm_target_defaults(iwm_graph_score)

add_executable(iwm_graph_eval graph_eval.cpp)
target_link_libraries(iwm_graph_eval PRIVATE iwm_graph_score iwm_dds iwm_plot CLI11::CLI11
                                             nlohmann_json::nlohmann_json)
iwm_target_defaults(iwm_graph_eval)

add_executable(iwm_graph_score_test score_test.cpp)
target_link_libraries(iwm_graph_score_test PRIVATE iwm_graph_score GTest::gtest_main)
iwm_target_defaults(iwm_graph_score_test)
gtest_discover_tests(iwm_graph_score_test PROPERTIES LABELS unit)
