lamina_test(NAME util_unit SOURCES util/test_util.c LIBS lamina_util LABELS serial)
lamina_test(NAME util_agree_2ranks EXE util_unit RANKS 2)
