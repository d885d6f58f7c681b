# lamina_precond: block preconditioners for the monolithic FSI Jacobian (FaCSI; docs/facsi.md). It works on a
# block-system view (facsi_system) and depends on core/la and core/util only (docs/architecture.md); its
# sub-solvers (precond/sub_*.c, docs/facsi.md "Sub-solvers") add hypre (BoomerAMG).
file(GLOB LAMINA_PRECOND_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(lamina_precond STATIC ${LAMINA_PRECOND_SOURCES})
target_link_libraries(lamina_precond PUBLIC lamina_la lamina_util lamina_deps::hypre MPI::MPI_C ${MATH_LIBRARY})
