# fluid: ALE Navier–Stokes P2–P1 element kernels (fsi/fluid.h): Jacobians vs finite differences,
# deformed-tet equivalence, closed-form integrals, invariances, Neumann loads. Serial (also under ASan).
lamina_test(NAME fluid_unit SOURCES fluid/test_fluid.c LIBS lamina_fsi lamina_fe lamina_util LABELS serial)
# bench/kernel_bench.c: time of the fluid element kernel (not a test; built with the tests).
lamina_add_exe(kernel_bench SOURCES ${CMAKE_SOURCE_DIR}/bench/kernel_bench.c LIBS lamina_fsi lamina_fe lamina_util)
