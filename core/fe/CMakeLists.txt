add_library(lamina_fe STATIC fe.c)
target_link_libraries(lamina_fe PUBLIC lamina_util ${MATH_LIBRARY})
