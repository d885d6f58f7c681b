add_library(lamina_util STATIC util.c)
target_link_libraries(lamina_util PUBLIC MPI::MPI_C ${MATH_LIBRARY})
