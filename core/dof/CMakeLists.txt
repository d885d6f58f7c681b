add_library(lamina_dof STATIC dof.c)
target_link_libraries(lamina_dof PUBLIC lamina_partition lamina_mesh lamina_la lamina_util MPI::MPI_C)
# the offline-partitioned mesh directory (dof_part.h; docs/parallel.md "Offline partitioning"): serial HDF5
target_sources(lamina_dof PRIVATE dof_part.c)
target_link_libraries(lamina_dof PUBLIC lamina_deps::hdf5)
