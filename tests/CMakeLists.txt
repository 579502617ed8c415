# One test executable per library (each libtorch process costs ~0.6 s to start): tests/<group>/*.cpp.
find_package(GTest REQUIRED)
include(GoogleTest)

function(nb_test_group group)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${group}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  set(target nb_tests_${group})
  add_executable(${target} ${srcs} ${CMAKE_CURRENT_SOURCE_DIR}/support/test_data.cpp)
  target_link_libraries(${target} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE NB_BINARY_DIR="${PROJECT_BINARY_DIR}")
  nb_warnings(${target})
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

nb_test_group(core nb_core)
if(TARGET nb_posegraph)
  nb_test_group(posegraph nb_posegraph)
endif()
if(TARGET nb_place)
  nb_test_group(place nb_place $<TARGET_NAME_IF_EXISTS:nb_synth_lib>)
endif()
if(TARGET nb_synth_lib)
  nb_test_group(synth nb_synth_lib)
endif()
if(TARGET nb_torch)
  nb_test_group(torch nb_torch $<TARGET_NAME_IF_EXISTS:nb_synth_lib> $<TARGET_NAME_IF_EXISTS:nb_train_lib>)
endif()

# Cross-check of nb_eval against an independent numpy implementation (Debian's python3 with numpy).
if(TARGET nb_eval)
  add_test(NAME eval.python_reference
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/kitti_eval_reference.py
                   --nb-eval $<TARGET_FILE:nb_eval> --gt-dir ${NB_SHARED_DATA_DEFAULT}/kitti/poses
                   --work ${CMAKE_CURRENT_BINARY_DIR}/eval_reference)
endif()
if(TARGET nb_infer_lib)
  nb_test_group(infer nb_infer_lib)
endif()
