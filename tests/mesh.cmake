# mesh module tests (tests/mesh/test_mesh.c): tube generator, Gmsh reader (runs gmsh), bad inputs.
lamina_test(NAME mesh_tube EXE test_mesh SOURCES mesh/test_mesh.c LIBS lamina_mesh ARGS tube LABELS serial)
lamina_test(NAME mesh_gmsh EXE test_mesh ARGS gmsh LABELS serial)
lamina_test(NAME mesh_bad_inputs EXE test_mesh ARGS bad LABELS serial)
# stenosis / stented generators (tests/mesh/test_stenosis.c) and the Gmsh stenosis (data/meshes/stenosis.geo).
lamina_test(NAME mesh_stenosis EXE test_stenosis SOURCES mesh/test_stenosis.c LIBS lamina_mesh ARGS stenosis LABELS serial)
lamina_test(NAME mesh_stented EXE test_stenosis ARGS stented LABELS serial)
lamina_test(NAME mesh_stenosis_gmsh EXE test_stenosis ARGS gmsh LABELS serial)
