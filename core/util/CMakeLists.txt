# util: errors, logging, timers, MPI context, version (util.c); signal handling for a graceful stop
# (usignal.c). LAMINA_VERSION here feeds util_version(); LAMINA_GIT_COMMIT comes from the top level.
add_library(lamina_util STATIC util.c usignal.c ufile.c umem.c ufault.c)
target_sources(lamina_util PRIVATE version.c) # lamina_version(), lamina_git_commit() of include/lamina/lamina.h
# The include directories of every lamina header, for all modules and their users (programs, parent projects,
# the installed package): "util/util.h", "fsi/fsi.h", "solver/solver.h", "lamina.h", <lamina/lamina.h>.
target_include_directories(lamina_util PUBLIC
  "$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/core;${PROJECT_SOURCE_DIR};${PROJECT_SOURCE_DIR}/include/lamina;${PROJECT_SOURCE_DIR}/include>"
  "$<INSTALL_INTERFACE:include/lamina;include>")
target_compile_definitions(lamina_util PRIVATE LAMINA_VERSION="${PROJECT_VERSION}")
target_link_libraries(lamina_util PUBLIC MPI::MPI_C ${MATH_LIBRARY})
