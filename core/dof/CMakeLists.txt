add_library(lamina_dof STATIC dof.c)
target_link_libraries(lamina_dof PUBLIC lamina_partition lamina_mesh lamina_la lamina_util MPI::MPI_C)
