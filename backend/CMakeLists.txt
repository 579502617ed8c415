# Back-end libraries: nb_posegraph (pose_graph/: SE(3) graph, Ceres optimiser, g2o I/O) and
# nb_place (place_recognition/: ORB vocabulary, database, loop detector). Apps: apps/*.cpp.
find_package(Ceres REQUIRED)

file(GLOB posegraph_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pose_graph/*.cpp)
if(posegraph_sources)
  add_library(nb_posegraph STATIC ${posegraph_sources})
  target_link_libraries(nb_posegraph PUBLIC nb_core Ceres::ceres)
  nb_warnings(nb_posegraph)
endif()

file(GLOB place_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/place_recognition/*.cpp)
if(place_sources)
  add_library(nb_place STATIC ${place_sources})
  target_link_libraries(nb_place PUBLIC nb_core)
  nb_warnings(nb_place)
endif()

# Each app names the libraries it needs in a first-line comment: "// links: nb_posegraph".
nb_add_executables(${CMAKE_CURRENT_SOURCE_DIR}/apps nb_core)
