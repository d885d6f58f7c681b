# lamina_precond: block preconditioners for the monolithic FSI Jacobian (FaCSI; docs/facsi.md).
file(GLOB LAMINA_PRECOND_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(lamina_precond STATIC ${LAMINA_PRECOND_SOURCES})
target_link_libraries(lamina_precond PUBLIC lamina_fsi lamina_la lamina_dof lamina_util)
# fsi/newton.c calls FaCSI (solver.type = facsi): lamina_fsi and lamina_precond depend on each other
# (a cycle of static libraries, which CMake repeats on the link line).
target_link_libraries(lamina_fsi PUBLIC lamina_precond)
