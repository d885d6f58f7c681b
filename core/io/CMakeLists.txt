# io: XDMF/HDF5 output (xdmf.c), CSV logs (csv.c); the data-file parser (config.*) is added by
# core/io/config.cmake, owned by the config engineer.
if(EXISTS ${CMAKE_CURRENT_LIST_DIR}/config.cmake)
  include(${CMAKE_CURRENT_LIST_DIR}/config.cmake)
endif()
add_library(lamina_io STATIC xdmf.c csv.c)
target_link_libraries(lamina_io PUBLIC lamina_util lamina_deps::hdf5 MPI::MPI_C ${MATH_LIBRARY})
target_sources(lamina_io PRIVATE checkpoint.c) # restart checkpoints (io_ckpt_*)
target_sources(lamina_io PRIVATE provenance.c) # run.ini/run.json (io_prov_*); needs config
target_link_libraries(lamina_io PUBLIC lamina_config)
target_sources(lamina_io PRIVATE mesh_config.c) # [mesh] keys -> core/mesh generator parameters (io_mesh_*)
target_link_libraries(lamina_io PUBLIC lamina_mesh)
target_sources(lamina_io PRIVATE outlock.c) # output-directory lock (io_lock_*, docs/running.md "Output-directory lock")
