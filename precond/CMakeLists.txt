# lamina_precond: block preconditioners for the monolithic FSI Jacobian (FaCSI; docs/facsi.md).
file(GLOB LAMINA_PRECOND_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(lamina_precond STATIC ${LAMINA_PRECOND_SOURCES})
target_link_libraries(lamina_precond PUBLIC lamina_fsi lamina_la lamina_dof lamina_util)
