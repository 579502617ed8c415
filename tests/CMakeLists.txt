# One test executable per library (each libtorch process costs ~0.6 s to start): tests/<group>/*.cpp.
find_package(GTest REQUIRED)
include(GoogleTest)

# nb_test_group(<group> [SERIAL] SOURCES <files>... LIBS <libs>...): one executable nb_tests_<group>;
# SERIAL: its tests never run beside others (they start several processes each).
function(nb_test_group group)
  cmake_parse_arguments(arg "SERIAL" "" "SOURCES;LIBS" ${ARGN})
  set(target nb_tests_${group})
  list(TRANSFORM arg_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/${group}/)
  add_executable(${target} ${arg_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/support/test_data.cpp)
  target_link_libraries(${target} PRIVATE ${arg_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE NB_BINARY_DIR="${PROJECT_BINARY_DIR}")
  nb_warnings(${target})
  set(serial "")
  if(arg_SERIAL)
    set(serial RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 ${serial})
endfunction()

nb_test_group(core LIBS nb_core SOURCES
  test_config.cpp test_direct_alignment.cpp test_env_integer.cpp test_geometry.cpp test_kitti_sequence.cpp test_motion_probe.cpp test_odometry_metrics.cpp
  test_parallel_for.cpp test_pose_io.cpp test_run_lock.cpp)
nb_test_group(posegraph LIBS nb_posegraph nb_test_support GTest::gmock SOURCES
  test_chordal_init.cpp test_g2o_io.cpp test_information.cpp test_nb_posegraph_app.cpp test_optimiser.cpp
  test_optimiser_config.cpp test_relative_pose_error.cpp test_robust.cpp test_se3_jacobian.cpp test_se3_manifold.cpp
  test_windowed_graph_sim.cpp)
nb_test_group(place LIBS nb_place nb_synth_lib SOURCES
  test_binary_descriptor.cpp test_bow_scoring.cpp test_database.cpp test_descriptor_index.cpp test_geometric_check.cpp test_kitti_place.cpp test_loop_detector.cpp
  test_loop_evaluation.cpp test_loop_islands.cpp test_loop_window.cpp test_orb_extractor.cpp test_vocabulary.cpp
  test_vocabulary_io.cpp)
nb_test_group(synth LIBS nb_synth_lib SOURCES
  test_synth_consistency.cpp test_synth_effects.cpp test_synth_geometry.cpp test_synth_sequence.cpp)
if(NB_WITH_TORCH)
  nb_test_group(torch LIBS nb_torch nb_synth_lib nb_train_lib nb_infer_lib SOURCES
    test_checkpoint_faults.cpp test_checkpoint_selection.cpp test_cpu_block_cache.cpp test_edge_calibration.cpp test_frame_cache.cpp test_losses.cpp test_model_export.cpp test_nets_training.cpp test_place_descriptor.cpp test_pose_refinement.cpp test_pose_windows.cpp test_torch_geometry.cpp test_train_config.cpp test_weight_average.cpp)
  nb_test_group(dist SERIAL LIBS nb_train_lib nb_synth_lib SOURCES test_distributed.cpp)
  add_dependencies(nb_tests_dist nb_train)  # the tests run the built nb_train
  nb_test_group(infer LIBS nb_infer_lib SOURCES
    test_crossed_windows.cpp test_nb_infer_app.cpp test_online_backend.cpp test_window_graph.cpp)
  target_compile_definitions(nb_tests_infer PRIVATE NB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  foreach(group torch dist infer)
    nb_torch_pch(nb_tests_${group})
  endforeach()
endif()

# Bad input fed to the built apps (message and exit code) and seeded fuzzing of the readers; the apps
# are dependencies so that the tests never run stale binaries. nb_infer / nb_train only with torch.
set(badinput_sources fixtures.cpp fuzz.cpp test_eval_inputs.cpp test_fuzz_parsers.cpp test_place_inputs.cpp
  test_posegraph_inputs.cpp test_train_synth_inputs.cpp)
set(badinput_libs nb_posegraph nb_place)
set(badinput_apps nb_eval nb_plot_log nb_posegraph_app nb_vocab nb_loops nb_synth nb_prepare)
if(NB_WITH_TORCH)
  list(APPEND badinput_sources test_fuzz_export.cpp test_infer_inputs.cpp)
  list(APPEND badinput_libs nb_infer_lib)
  list(APPEND badinput_apps nb_infer nb_train)
endif()
nb_test_group(badinput LIBS ${badinput_libs} SOURCES ${badinput_sources})
target_compile_definitions(nb_tests_badinput PRIVATE NB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(nb_tests_badinput ${badinput_apps})

# Every command line of the project's tools shown in README.md and docs/ parses (run_app's --parse-only).
add_test(NAME docs.commands_parse
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/doc_commands.py --root ${PROJECT_SOURCE_DIR}
                 --build ${PROJECT_BINARY_DIR})

# Cross-check of nb_eval against an independent numpy implementation (Debian's python3 with numpy).
if(TARGET nb_eval)
  add_test(NAME eval.python_reference
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/kitti_eval_reference.py
                   --nb-eval $<TARGET_FILE:nb_eval> --gt-dir ${NB_SHARED_DATA_DEFAULT}/kitti/poses
                   --work ${CMAKE_CURRENT_BINARY_DIR}/eval_reference)
endif()
