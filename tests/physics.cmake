# physics of the monolithic FSI problem (tests/fsi/test_physics.c; docs/verification-physics.md):
# materials per region, membrane materials per triangle, total-pressure boundary Jacobian,
# BDF1/BDF2 temporal self-convergence (wall alone, coupled), and the end-to-end `lamina run`.
if(TARGET lamina_fsi AND EXISTS ${CMAKE_SOURCE_DIR}/fsi/fsi.h)
  lamina_test(NAME physics_materials EXE test_physics SOURCES fsi/test_physics.c LIBS lamina_fsi RANKS 1
              ARGS materials)
  lamina_test(NAME physics_materials_2ranks EXE test_physics RANKS 2 ARGS materials)
  lamina_test(NAME physics_membrane EXE test_physics RANKS 2 ARGS membrane)
  lamina_test(NAME physics_total_pressure_fd EXE test_physics RANKS 1 ARGS totalp)
  lamina_test(NAME physics_order_wall EXE test_physics RANKS 1 ARGS order_wall)
endif()
# (test_physics order_fsi, the coupled self-convergence, takes ~60 s: run by hand; docs/verification-physics.md)
