# Training: library nb_train_lib (also used by the torch tests; with torch.distributed), nb_train, and nb_export (checkpoint ->
# TorchScript models for nb_infer).
add_library(nb_train_lib STATIC checkpoint.cpp checkpoint_selection.cpp communicator.cpp edge_calibration.cpp gradient_buckets.cpp weight_average.cpp
  model_export.cpp train_config.cpp trainer.cpp validation.cpp)
target_link_libraries(nb_train_lib PUBLIC nb_torch)
include(NbDistributed)
nb_enable_distributed(nb_train_lib)
nb_warnings(nb_train_lib)
nb_torch_pch(nb_train_lib)

nb_add_app(nb_train nb_train.cpp nb_train_lib)
nb_add_app(nb_export nb_export.cpp nb_train_lib)
nb_torch_pch(nb_train)
nb_torch_pch(nb_export)
