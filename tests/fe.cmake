lamina_test(NAME fe_unit SOURCES fe/test_fe.c LIBS lamina_fe LABELS serial)
