# config: the data-file parser (INI via the system inih library). Included by core/io/CMakeLists.txt.
add_library(lamina_config STATIC ${CMAKE_CURRENT_LIST_DIR}/config.c)
target_link_libraries(lamina_config PUBLIC lamina_util PkgConfig::INIH ${MATH_LIBRARY})
