# nb_core: the torch-free core (geometry, io, data, eval, config, app).
# nb_torch: the learning parts (models, losses, torch geometry), only with NB_WITH_TORCH.
# Sources are globbed per folder so a new concept is a new file, not a CMake edit.
set(NB_CORE_DIRS app config data eval geometry io)
set(NB_TORCH_DIRS models losses torch)

set(core_sources)
foreach(dir ${NB_CORE_DIRS})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  list(APPEND core_sources ${srcs})
endforeach()
add_library(nb_core STATIC ${core_sources})
target_include_directories(nb_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(nb_core PUBLIC Eigen3::Eigen ${OpenCV_LIBS} yaml-cpp CLI11::CLI11 Threads::Threads)
target_compile_definitions(nb_core PUBLIC NB_SHARED_DATA_DEFAULT="${NB_SHARED_DATA_DEFAULT}")
nb_warnings(nb_core)

if(NB_WITH_TORCH)
  set(torch_sources)
  foreach(dir ${NB_TORCH_DIRS})
    file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
    list(APPEND torch_sources ${srcs})
  endforeach()
  if(torch_sources)
    add_library(nb_torch STATIC ${torch_sources})
    target_link_libraries(nb_torch PUBLIC nb_core ${TORCH_LIBRARIES})
    target_compile_options(nb_torch PUBLIC ${NB_TORCH_CXX_FLAGS})
    nb_warnings(nb_torch)
  endif()
endif()

# Executables of the core: one file each in apps/.
nb_add_executables(${CMAKE_CURRENT_SOURCE_DIR}/apps nb_core)

# The synthetic stereo world (nb_synth), a library of its own: synth/*.cpp; its app is synth/apps/.
file(GLOB synth_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/synth/*.cpp)
if(synth_sources)
  add_library(nb_synth_lib STATIC ${synth_sources})
  target_link_libraries(nb_synth_lib PUBLIC nb_core)
  nb_warnings(nb_synth_lib)
  nb_add_executables(${CMAKE_CURRENT_SOURCE_DIR}/synth/apps nb_synth_lib)
endif()
