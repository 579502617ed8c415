# Benchmarks: one executable each, printing a table with its reference measured in the same run.
nb_add_app(bench_eval bench_eval.cpp nb_core)
nb_add_app(bench_posegraph bench_posegraph.cpp nb_posegraph nb_test_support)
nb_add_app(bench_place bench_place.cpp nb_place)
nb_add_app(bench_synth bench_synth.cpp nb_synth_lib)
if(NB_WITH_TORCH)
  nb_add_app(bench_train bench_train.cpp nb_torch)
  nb_add_app(bench_pose_probe bench_pose_probe.cpp nb_train_lib)
endif()
