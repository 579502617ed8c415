# Inference: the front-end (pose-net windows -> windowed pose graph), loop closing with the depth net's
# metric depth, and nb_infer (odometry + loops + global pose graph). Library nb_infer_lib; apps/*.cpp.
if(NOT TARGET nb_posegraph OR NOT TARGET nb_place OR NOT TARGET nb_train_lib)
  message(STATUS "Skipping infer/: needs nb_posegraph, nb_place and nb_train_lib")
  return()
endif()
file(GLOB infer_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(nb_infer_lib STATIC ${infer_sources})
target_link_libraries(nb_infer_lib PUBLIC nb_train_lib nb_posegraph nb_place)
nb_warnings(nb_infer_lib)
nb_add_executables(${CMAKE_CURRENT_SOURCE_DIR}/apps nb_infer_lib)
