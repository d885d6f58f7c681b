# dof + partition: distributed mesh, numbering, ownership, fields, monolithic map (docs/parallel.md).
lamina_test(NAME dof_1rank EXE test_dof SOURCES dof/test_dof.c LIBS lamina_dof lamina_fe lamina_partition lamina_mesh lamina_la lamina_util RANKS 1)
lamina_test(NAME dof_2ranks EXE test_dof RANKS 2)
