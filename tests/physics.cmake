# physics of the monolithic FSI problem (tests/fsi/test_physics.c; docs/verification-physics.md):
# materials per region, membrane materials per triangle, total-pressure boundary Jacobian,
# BDF1/BDF2 temporal self-convergence (wall alone, coupled), and the end-to-end `lamina run`.
if(TARGET lamina_fsi AND EXISTS ${CMAKE_SOURCE_DIR}/fsi/fsi.h)
  lamina_test(NAME physics_materials EXE test_physics SOURCES fsi/test_physics.c LIBS lamina_solver RANKS 1
              ARGS materials)
  lamina_test(NAME physics_materials_2ranks EXE test_physics RANKS 2 ARGS materials)
  lamina_test(NAME physics_membrane EXE test_physics RANKS 2 ARGS membrane)
  lamina_test(NAME physics_total_pressure_fd EXE test_physics RANKS 1 ARGS totalp)
  lamina_test(NAME physics_order_wall EXE test_physics RANKS 1 ARGS order_wall)
endif()
# coupled BDF1/BDF2 self-convergence (u and d_s), ~60 s on a loaded 2-core machine
if(TARGET test_physics)
  lamina_test(NAME physics_order_fsi EXE test_physics RANKS 1 ARGS order_fsi)
  set_tests_properties(physics_order_fsi PROPERTIES TIMEOUT 300)
endif()
# end to end: `lamina run data/tube.ini` on 2 ranks (short tube, 3 steps, direct solver), then
# tests/fsi/check_run.py checks steps.csv, probe_theta0.csv and the three XDMF files (meshio).
if(TARGET lamina AND EXISTS /usr/bin/python3)
  add_test(NAME physics_lamina_run
           COMMAND sh -c "rm -rf out_e2e && ${MPIEXEC_EXECUTABLE} --oversubscribe -n 2 $<TARGET_FILE:lamina> run \
${CMAKE_SOURCE_DIR}/data/tube.ini -s time.end=0.0015 -s solver.type=direct -s mesh.length=2 -s mesh.n_axial=4 \
-s output.directory=out_e2e -s output.log_level=warn && /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/fsi/check_run.py out_e2e 3 4")
endif()
# energy (eq. 25) after a pulse: monotone decay for BDF1 (both boundary kinds); BDF2 with the
# total-pressure sections: its G-norm E_G = 1/2 [E(X^{n+1}) + E(2X^{n+1} - X^n)] does not grow from step 3 on
if(TARGET test_physics)
  lamina_test(NAME physics_energy_bdf1_normal EXE test_physics RANKS 1 ARGS energy normal_stress bdf1 normal_stress)
  lamina_test(NAME physics_energy_bdf1_total EXE test_physics RANKS 1 ARGS energy total_pressure bdf1 total_pressure)
  lamina_test(NAME physics_energy_bdf2_total EXE test_physics RANKS 2 ARGS energy total_pressure bdf2 total_pressure)
  # with an RCR outlet (Pd = 0): E_fsi + 1/2 C Pc^2 decays (BDF1) / its G-norm does not grow (BDF2), direct solver
  lamina_test(NAME physics_energy_bdf1_rcr EXE test_physics RANKS 1 ARGS energy total_pressure bdf1 rcr)
  lamina_test(NAME physics_energy_bdf2_rcr EXE test_physics RANKS 2 ARGS energy total_pressure bdf2 rcr)
endif()
