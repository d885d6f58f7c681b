lamina_test(NAME structure_unit SOURCES structure/test_structure.c LIBS lamina_fsi lamina_fe lamina_util LABELS serial)
