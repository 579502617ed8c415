# nb_train: the training loop (library nb_train_lib, also used by the torch tests) and its executable.
file(GLOB train_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM train_sources ${CMAKE_CURRENT_SOURCE_DIR}/nb_train.cpp)
add_library(nb_train_lib STATIC ${train_sources})
target_link_libraries(nb_train_lib PUBLIC nb_torch)
nb_warnings(nb_train_lib)

add_executable(nb_train nb_train.cpp)
target_link_libraries(nb_train PRIVATE nb_train_lib)
nb_warnings(nb_train)
