# lamina_mesh: mesh structure, checks/statistics, straight-tube, stenosis and stented generators, Gmsh MSH 4.1 reader.
add_library(lamina_mesh STATIC mesh.c mesh_tube.c mesh_msh.c mesh_stenosis.c)
target_link_libraries(lamina_mesh PUBLIC lamina_util ${MATH_LIBRARY})
