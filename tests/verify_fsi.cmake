# Physics verification of the fluid and wall element kernels (docs/verification-physics.md), driven by
# the tests' own small assembly loops. The kernel sources are compiled into the test executables
# directly (not through lamina_fsi) so these tests stay independent of the monolithic FSI assembly.
set(VERIFY_FSI_LIBS lamina_dof lamina_fe lamina_la lamina_mesh lamina_partition lamina_util)
lamina_add_exe(test_fluid_mms SOURCES verify/test_fluid_mms.c ../fsi/fluid.c LIBS ${VERIFY_FSI_LIBS})
lamina_test(NAME verify_fluid_fixed_np1 EXE test_fluid_mms RANKS 1 ARGS fixed fluid_fixed_np1.txt)
lamina_test(NAME verify_fluid_moving_np1 EXE test_fluid_mms RANKS 1 ARGS moving fluid_moving_np1.txt)
lamina_test(NAME verify_fluid_moving_np2 EXE test_fluid_mms RANKS 2 ARGS moving fluid_moving_np2.txt)
set_tests_properties(verify_fluid_moving_np1 PROPERTIES FIXTURES_SETUP fluid_moving_np1)
set_tests_properties(verify_fluid_moving_np2 PROPERTIES FIXTURES_SETUP fluid_moving_np2)
lamina_test(NAME verify_fluid_moving_np1_vs_np2 EXE test_fluid_mms
            ARGS compare fluid_moving_np1.txt fluid_moving_np2.txt)
set_tests_properties(verify_fluid_moving_np1_vs_np2 PROPERTIES
                     FIXTURES_REQUIRED "fluid_moving_np1;fluid_moving_np2")
lamina_test(NAME verify_fluid_time_np1 EXE test_fluid_mms RANKS 1 ARGS time fluid_time_np1.txt)
lamina_add_exe(test_wall_lame SOURCES verify/test_wall_lame.c ../fsi/wall.c ../fsi/post_kernel.c ../fsi/fluid.c
               LIBS ${VERIFY_FSI_LIBS})
lamina_test(NAME verify_wall_lame_np1 EXE test_wall_lame RANKS 1 ARGS wall_lame_np1.txt)
# Lame with the tissue support (fsi/wall.h Robin kernels, every component and normal only)
lamina_add_exe(test_wall_lame_robin SOURCES verify/test_wall_lame_robin.c ../fsi/wall.c LIBS ${VERIFY_FSI_LIBS})
lamina_test(NAME verify_wall_lame_robin_all EXE test_wall_lame_robin RANKS 1 ARGS all wall_lame_robin_all.txt)
lamina_test(NAME verify_wall_lame_robin_normal EXE test_wall_lame_robin RANKS 1 ARGS normal wall_lame_robin_normal.txt)
