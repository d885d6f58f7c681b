# stent (fsi/stent.h): strut pattern unit checks, the strut area fraction through the membrane quadrature
# points converging to the exact fraction, bit-identity of the disabled stent, a full stent = a uniform
# strut membrane, and a 2-step `lamina run` with the stent writing the interface cell field "stent".
if(TARGET lamina_fsi AND EXISTS ${CMAKE_SOURCE_DIR}/fsi/stent.h)
  lamina_test(NAME stent_pattern EXE test_stent SOURCES stent/test_stent.c LIBS lamina_solver RANKS 1 ARGS pattern)
  lamina_test(NAME stent_area EXE test_stent RANKS 1 ARGS area)
  lamina_test(NAME stent_identical EXE test_stent RANKS 1 ARGS identical)
  lamina_test(NAME stent_uniform EXE test_stent RANKS 1 ARGS uniform)
  if(TARGET lamina)
    add_test(NAME stent_run
             COMMAND sh -c "rm -rf out_stent_run && ${MPIEXEC_EXECUTABLE} --oversubscribe -n 2 $<TARGET_FILE:lamina> run \
${CMAKE_SOURCE_DIR}/data/tube.ini -s mesh.length=2 -s mesh.n_axial=8 -s membrane.thickness=0.012 \
-s stent.enabled=true -s stent.start=0.5 -s stent.length=1 -s stent.rings=3 -s stent.crowns=4 -s stent.gap=0.1 \
-s stent.links=2 -s stent.strut_width=0.05 -s time.end=1e-3 -s output.directory=out_stent_run \
-s output.log_level=info && /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/stent/check_stent_run.py \
out_stent_run 2 0.475 1.525")
    set_tests_properties(stent_run PROPERTIES PROCESSORS 2 ENVIRONMENT
      "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endif()
endif()
# bad [stent] input: exit status 2 with a message naming the key, on all ranks together
if(TARGET lamina)
  set(LAMINA_STENT_STATUS ${CMAKE_CURRENT_SOURCE_DIR}/provenance/expect_status.sh)
  add_test(NAME stent_bad_thickness COMMAND ${LAMINA_STENT_STATUS} 2 "stent.enabled = true needs membrane.thickness > 0"
           $<TARGET_FILE:lamina> run ${CMAKE_SOURCE_DIR}/data/tube.ini -s stent.enabled=true -s output.directory=out_stent_bad)
  add_test(NAME stent_bad_gap_2ranks COMMAND ${LAMINA_STENT_STATUS} 2 "\\[stent\\] gap = 0.5 with rings = 6"
           ${MPIEXEC_EXECUTABLE} --oversubscribe -n 2 $<TARGET_FILE:lamina> run ${CMAKE_SOURCE_DIR}/data/tube.ini
           -s stent.enabled=true -s membrane.thickness=0.012 -s stent.gap=0.5 -s output.directory=out_stent_bad2)
  set_tests_properties(stent_bad_thickness stent_bad_gap_2ranks PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(stent_bad_gap_2ranks PROPERTIES PROCESSORS 2)
  # resolved-stent keys: a coarsening that leaves no core (16 / 2^3 = 2 cells) is an input error on 2 ranks
  add_test(NAME stent_mesh_bad_coarsening_2ranks COMMAND ${LAMINA_STENT_STATUS} 2
           "lumen_coarsening = 3 with n_circ x refinement = 16" ${MPIEXEC_EXECUTABLE} --oversubscribe -n 2
           $<TARGET_FILE:lamina> mesh ${CMAKE_SOURCE_DIR}/data/stented.ini -s mesh.lumen_coarsening=3
           -s output.directory=out_stent_bad3)
  set_tests_properties(stent_mesh_bad_coarsening_2ranks PROPERTIES PROCESSORS 2 ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endif()
# strut-area convergence on the graded stented mesh (tests/stent/test_stent_mesh.c; docs/mesh.md "Resolved stent")
if(TARGET lamina_fsi AND EXISTS ${CMAKE_SOURCE_DIR}/fsi/stent.h)
  lamina_test(NAME stent_mesh_converge EXE test_stent_mesh SOURCES stent/test_stent_mesh.c LIBS lamina_solver
              ARGS converge)
endif()
