# Project-wide warning flags, applied per target so third-party headers are not affected. NB_WERROR (CI
# sets it through .ci/run) makes them errors; off by default, since a newer compiler may warn where GCC 12 does not.
option(NB_WERROR "Treat warnings in the project's own code as errors" OFF)
function(nb_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  if(NB_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
