# mesh module tests (tests/mesh/test_mesh.c): tube generator, Gmsh reader (runs gmsh), bad inputs.
lamina_test(NAME mesh_tube EXE test_mesh SOURCES mesh/test_mesh.c LIBS lamina_mesh ARGS tube LABELS serial)
lamina_test(NAME mesh_gmsh EXE test_mesh ARGS gmsh LABELS serial)
lamina_test(NAME mesh_bad_inputs EXE test_mesh ARGS bad LABELS serial)
