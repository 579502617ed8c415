# Finds libtorch: Debian's libtorch-dev (1.13, CPU) by default, or a PyTorch 2.x install
# (CUDA) when Torch_DIR / CMAKE_PREFIX_PATH points at torch.utils.cmake_prefix_path.
find_package(Torch QUIET CONFIG)
if(NOT Torch_FOUND)
  # Debian installs TorchConfig.cmake under the multiarch lib dir.
  find_package(Torch REQUIRED CONFIG PATHS /usr/lib/x86_64-linux-gnu/cmake/Torch /usr/share/cmake/Torch)
endif()
# TORCH_CXX_FLAGS carries the _GLIBCXX_USE_CXX11_ABI setting the library was built with.
separate_arguments(NB_TORCH_CXX_FLAGS UNIX_COMMAND "${TORCH_CXX_FLAGS}")
