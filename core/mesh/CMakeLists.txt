# lamina_mesh: mesh structure, checks/statistics, straight-tube generator, Gmsh MSH 4.1 reader.
add_library(lamina_mesh STATIC mesh.c mesh_tube.c mesh_msh.c)
target_link_libraries(lamina_mesh PUBLIC lamina_util ${MATH_LIBRARY})
