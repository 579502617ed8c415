# nb_test_support: simulators shared by the tests and the benchmarks (kept out of the back-end libraries).
add_library(nb_test_support STATIC windowed_graph_sim.cpp)
target_link_libraries(nb_test_support PUBLIC nb_posegraph)
target_include_directories(nb_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests)
nb_warnings(nb_test_support)
