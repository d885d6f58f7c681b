# Linear solver of the Newton loop (fsi/newton.c, docs/facsi.md): FaCSI-GMRES reproduces the direct
# solver's Newton iterates, 1 vs 2 ranks agree (solution and GMRES counts), and GMRES
# non-convergence with solver.on_failure = error stops `lamina run` on 2 ranks.
if(TARGET lamina_precond AND TARGET lamina_fsi)
  lamina_test(NAME solver_facsi_vs_direct EXE test_solver SOURCES fsi/test_solver.c LIBS lamina_solver
              RANKS 1 ARGS same)
  lamina_test(NAME solver_facsi_np1 EXE test_solver RANKS 1 ARGS run solver_np1.txt)
  lamina_test(NAME solver_facsi_np2 EXE test_solver RANKS 2 ARGS run solver_np2.txt)
  set_tests_properties(solver_facsi_np1 solver_facsi_np2 PROPERTIES FIXTURES_SETUP solver_ranks)
  lamina_test(NAME solver_facsi_np1_vs_np2 EXE test_solver ARGS compare solver_np1.txt solver_np2.txt)
  set_tests_properties(solver_facsi_np1_vs_np2 PROPERTIES FIXTURES_REQUIRED solver_ranks)
  if(TARGET lamina)
    add_test(NAME solver_gmres_failure COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/expect_fail.sh
             "GMRES.*did not converge.*after 2 iterations"
             ${MPIEXEC_EXECUTABLE} --oversubscribe -n 2 $<TARGET_FILE:lamina> run ${CMAKE_SOURCE_DIR}/data/tube.ini
             -s solver.type=facsi -s solver.max_iterations=2 -s solver.on_failure=error -s time.end=5e-4
             -s output.directory=solver_gmres_failure)
    set_tests_properties(solver_gmres_failure PROPERTIES ENVIRONMENT
      "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2)
  endif()
endif()

# Eisenstat-Walker forcing and on_failure = continue, through `lamina run` (tiny tube, 2 steps).
if(TARGET lamina)
  set(LAMINA_SOLVER_TINY -s mesh.length=1 -s mesh.n_axial=2 -s time.end=1e-3 -s solver.type=facsi
      -s output.every=1000)
  foreach(mode ew continue)
    if(mode STREQUAL "ew")
      set(extra -s solver.eisenstat_walker=true)
    else()
      set(extra -s solver.max_iterations=12 -s solver.on_failure=continue -s newton.max_iterations=30
          -s solver.eisenstat_walker=false)
    endif()
    add_test(NAME solver_${mode}_run COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe -n 2 $<TARGET_FILE:lamina> run
             ${CMAKE_SOURCE_DIR}/data/tube.ini ${LAMINA_SOLVER_TINY} ${extra} -s output.directory=solver_${mode})
    set_tests_properties(solver_${mode}_run PROPERTIES FIXTURES_SETUP solver_${mode} ENVIRONMENT
      "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2)
    add_test(NAME solver_${mode}_check COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_solver_csv.py
             solver_${mode} ${mode} 2)
    set_tests_properties(solver_${mode}_check PROPERTIES FIXTURES_REQUIRED solver_${mode}
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endforeach()
endif()
