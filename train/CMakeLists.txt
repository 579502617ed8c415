# Training: library nb_train_lib (also used by the torch tests), nb_train, and nb_export (checkpoint ->
# TorchScript models for nb_infer).
add_library(nb_train_lib STATIC checkpoint.cpp edge_calibration.cpp model_export.cpp train_config.cpp trainer.cpp
  validation.cpp)
target_link_libraries(nb_train_lib PUBLIC nb_torch)
nb_warnings(nb_train_lib)

nb_add_app(nb_train nb_train.cpp nb_train_lib)
nb_add_app(nb_export nb_export.cpp nb_train_lib)
