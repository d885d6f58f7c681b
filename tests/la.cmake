# la: Trilinos shim tests (assembly, GMRES+ML, direct solvers, products) on 1 and 2 ranks.
lamina_test(NAME la_unit_1rank SOURCES la/test_la.c LIBS lamina_la lamina_util RANKS 1)
lamina_test(NAME la_unit_2ranks EXE la_unit_1rank RANKS 2)
