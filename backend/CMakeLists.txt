# Back-end libraries: nb_posegraph (pose_graph/: SE(3) graph, Ceres optimiser, g2o I/O) and
# nb_place (place_recognition/: ORB vocabulary, database, loop detector); their apps in apps/.
find_package(Ceres REQUIRED)

add_library(nb_posegraph STATIC
  pose_graph/chordal_init.cpp pose_graph/g2o_io.cpp pose_graph/information.cpp pose_graph/keyframe_graph.cpp pose_graph/online_backend.cpp pose_graph/optimiser.cpp
  pose_graph/optimiser_config.cpp pose_graph/pose_graph.cpp pose_graph/relative_pose_error.cpp
  pose_graph/report_json.cpp pose_graph/robust.cpp pose_graph/se3_jacobian.cpp pose_graph/se3_manifold.cpp)
target_link_libraries(nb_posegraph PUBLIC nb_core Ceres::ceres)
nb_warnings(nb_posegraph)

add_library(nb_place STATIC
  place_recognition/batch_extraction.cpp place_recognition/binary_descriptor.cpp place_recognition/bow_vector.cpp
  place_recognition/database.cpp place_recognition/descriptor_index.cpp place_recognition/geometric_check.cpp place_recognition/image_list.cpp
  place_recognition/loop_detector.cpp place_recognition/loop_evaluation.cpp place_recognition/loop_islands.cpp
  place_recognition/orb_extractor.cpp place_recognition/vocabulary.cpp place_recognition/vocabulary_io.cpp)
target_link_libraries(nb_place PUBLIC nb_core)
nb_warnings(nb_place)

nb_add_app(nb_posegraph apps/nb_posegraph.cpp nb_posegraph)
nb_add_app(nb_vocab apps/nb_vocab.cpp nb_place)
nb_add_app(nb_loops apps/nb_loops.cpp nb_place)
