# nb_add_app(<name> <source> <libs>...): an executable <name> from one source linked to <libs>. A name
# that is already a library target (nb_posegraph) gets the target <name>_app; the binary keeps <name>.
function(nb_add_app name source)
  set(target ${name})
  if(TARGET ${name})
    set(target ${name}_app)
  endif()
  add_executable(${target} ${source})
  set_target_properties(${target} PROPERTIES OUTPUT_NAME ${name})
  target_link_libraries(${target} PRIVATE ${ARGN})
  target_compile_definitions(${target} PRIVATE NB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  nb_warnings(${target})
endfunction()
