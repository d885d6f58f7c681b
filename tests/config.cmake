# config: data-file parsing, validation, -s overrides, config_print round trip; docs/data-file.md up to date.
if(TARGET lamina_config)
  lamina_test(NAME config_unit SOURCES config/test_config.c LIBS lamina_config LABELS serial)
  lamina_test(NAME config_docs_up_to_date EXE config_gen_docs SOURCES config/gen_docs.c LIBS lamina_config
              LABELS serial)
endif()
