# Project-wide warning flags, applied per target so third-party headers are not affected.
function(nb_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
endfunction()
