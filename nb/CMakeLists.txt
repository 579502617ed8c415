# nb_core: the torch-free core (base, geometry, io, data, eval, config, app, refine's direct alignment).
# nb_torch: the learning parts (models, losses, torch geometry), only with NB_WITH_TORCH.
# nb_synth_lib: the synthetic stereo world (synth/) and its app nb_synth.
add_library(nb_core STATIC
  app/app.cpp app/progress_bar.cpp
  base/env_integer.cpp base/parallel_for.cpp
  config/config_reader.cpp
  data/depth_png.cpp data/frame_cache.cpp data/kitti_calib.cpp data/kitti_sequence.cpp data/pinhole_camera.cpp
  eval/edge_sigmas.cpp eval/eval_plots.cpp eval/loop_truth.cpp eval/metrics_report.cpp eval/motion_probe.cpp eval/odometry_metrics.cpp
  geometry/euler.cpp geometry/quaternion.cpp geometry/se3.cpp geometry/so3.cpp geometry/window_edges.cpp
  io/atomic_file.cpp io/line_reader.cpp io/path_checks.cpp io/pose_checks.cpp io/pose_io.cpp io/run_lock.cpp io/sink_file.cpp
  refine/direct_alignment.cpp refine/pose_refinement_options.cpp)
target_include_directories(nb_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(nb_core PUBLIC Eigen3::Eigen ${OpenCV_LIBS} yaml-cpp CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(nb_core PUBLIC NB_SHARED_DATA_DEFAULT="${NB_SHARED_DATA_DEFAULT}")
nb_warnings(nb_core)

if(NB_WITH_TORCH)
  add_library(nb_torch STATIC
    models/depth_net.cpp models/place_descriptor.cpp models/pose_net.cpp models/pose_windows.cpp models/resnet_encoder.cpp
    losses/cycle_consistency.cpp losses/photometric.cpp losses/pose_distillation.cpp losses/smoothness.cpp losses/ssim.cpp losses/window_loss.cpp
    refine/adam_refinement.cpp refine/keyframe_tracking.cpp refine/pose_refinement.cpp
    torch/cpu_block_cache.cpp torch/geometry.cpp torch/runtime.cpp torch/window_dataset.cpp torch/window_loader.cpp)
  target_link_libraries(nb_torch PUBLIC nb_core ${TORCH_LIBRARIES})
  target_compile_options(nb_torch PUBLIC ${NB_TORCH_CXX_FLAGS})
  nb_warnings(nb_torch)
  nb_torch_pch(nb_torch)
endif()

nb_add_app(nb_eval apps/nb_eval.cpp nb_core)
nb_add_app(nb_prepare apps/nb_prepare.cpp nb_core)
nb_add_app(nb_plot_log apps/nb_plot_log.cpp nb_core)

add_library(nb_synth_lib STATIC
  synth/camera_effects.cpp synth/noise.cpp synth/renderer.cpp synth/route.cpp
  synth/stereo_rig.cpp synth/street_grid.cpp synth/synth_options.cpp synth/synth_scene.cpp
  synth/synth_writer.cpp synth/texture.cpp synth/world.cpp)
target_link_libraries(nb_synth_lib PUBLIC nb_core)
nb_warnings(nb_synth_lib)
nb_add_app(nb_synth synth/apps/nb_synth.cpp nb_synth_lib)
