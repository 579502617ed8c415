cmake_minimum_required(VERSION 3.18)
project(NeuralBundler VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(NB_BUILD_TESTS "Build the test executables" ON)
option(NB_BUILD_BENCH "Build the benchmarks" ON)
option(NB_WITH_TORCH "Build the learning parts (libtorch)" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/third_party/cmake)
include(NbWarnings)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Threads REQUIRED)
if(NB_WITH_TORCH)
  include(NbFindTorch)
endif()

# Paths that tests and benchmarks use to find ../shared/data (overridable by NB_SHARED_DATA at run time).
set(NB_SHARED_DATA_DEFAULT "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data")

enable_testing()
add_subdirectory(nb)
# Modules added by later work; each folder has its own CMakeLists.txt.
foreach(module backend train infer bench tests)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    if((module STREQUAL "tests" AND NOT NB_BUILD_TESTS) OR (module STREQUAL "bench" AND NOT NB_BUILD_BENCH))
      continue()
    endif()
    if(module MATCHES "^(train|infer)$" AND NOT NB_WITH_TORCH)
      continue()
    endif()
    add_subdirectory(${module})
  endif()
endforeach()
