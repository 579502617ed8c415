# Finds libtorch: Debian's libtorch-dev (1.13, CPU) by default, or a PyTorch 2.x install
# (CUDA) when Torch_DIR / CMAKE_PREFIX_PATH points at torch.utils.cmake_prefix_path.
find_package(Torch QUIET CONFIG)
if(NOT Torch_FOUND)
  # Debian installs TorchConfig.cmake under the multiarch lib dir.
  find_package(Torch REQUIRED CONFIG PATHS /usr/lib/x86_64-linux-gnu/cmake/Torch /usr/share/cmake/Torch)
endif()
# TORCH_CXX_FLAGS carries the _GLIBCXX_USE_CXX11_ABI setting the library was built with.
separate_arguments(NB_TORCH_CXX_FLAGS UNIX_COMMAND "${TORCH_CXX_FLAGS}")

# nb_torch_pch(<target>): the target compiles against the libtorch headers precompiled once for nb_torch.
# torch/torch.h alone parses in ~16 s; about 60 files include it (docs/results/build_time.md).
function(nb_torch_pch target)
  if(target STREQUAL nb_torch)
    target_precompile_headers(nb_torch PRIVATE <torch/torch.h> <torch/script.h>)
  else()
    target_precompile_headers(${target} REUSE_FROM nb_torch)
  endif()
endfunction()
