# Benchmarks: one executable per bench/*.cpp, printing a table; the first line names extra libraries
# ("// links: nb_posegraph"). Files that need a library that is not built are skipped.
nb_add_executables(${CMAKE_CURRENT_SOURCE_DIR} nb_core)
