file(GLOB LAMINA_FSI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(lamina_fsi STATIC ${LAMINA_FSI_SOURCES})
target_link_libraries(lamina_fsi PUBLIC lamina_dof lamina_la lamina_io lamina_config lamina_mesh lamina_partition
                      lamina_fe lamina_util ${MATH_LIBRARY})
