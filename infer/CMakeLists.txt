# Inference: exported TorchScript models only (nothing from train/): the front-end (pose-net windows ->
# windowed pose graph), loop closing (crossed windows or PnP), nb_infer.
add_library(nb_infer_lib STATIC crossed_windows.cpp depth_map.cpp export_metadata.cpp exported_models.cpp loop_closing.cpp frame_descriptors.cpp
  window_graph.cpp)
target_link_libraries(nb_infer_lib PUBLIC nb_torch nb_posegraph nb_place)
nb_warnings(nb_infer_lib)
nb_torch_pch(nb_infer_lib)

nb_add_app(nb_infer apps/nb_infer.cpp nb_infer_lib)
nb_torch_pch(nb_infer)
