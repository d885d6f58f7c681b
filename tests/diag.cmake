# Failure diagnosis and the lateral shift (fsi/diagnose.h; docs/running.md "Failure diagnosis",
# docs/output.md "steps.csv: lateral shift"): the inflow of kinetic energy through the open sections of a
# prescribed velocity against the closed form, the smallest ALE Jacobian (identity, uniform expansion, one
# vertex reflected through its tet, named by global id and centroid), the lateral shift of a radial, a rigid
# and a half-sine displacement and the three axis definitions, and the hint solver_diag_failure gives for
# prescribed states (nothing, inflow, inverted element, round-off breakdown, growing bending); on 1 and 2
# ranks (collective reductions).
if(TARGET lamina_solver AND EXISTS ${CMAKE_SOURCE_DIR}/fsi/diagnose.h)
  lamina_test(NAME diag_inflow EXE test_diagnose SOURCES diag/test_diagnose.c LIBS lamina_solver RANKS 1 ARGS inflow)
  lamina_test(NAME diag_ale EXE test_diagnose RANKS 1 ARGS ale)
  lamina_test(NAME diag_lateral EXE test_diagnose RANKS 1 ARGS lateral)
  lamina_test(NAME diag_hints EXE test_diagnose RANKS 1 ARGS hints)
  foreach(mode inflow ale lateral hints)
    lamina_test(NAME diag_${mode}_np2 EXE test_diagnose RANKS 2 ARGS ${mode})
  endforeach()
endif()
# steps.csv lateral_shift of data/tube.ini (an axisymmetric inflation) through `lamina run`, 6 steps on 2 ranks:
# the column after jacobians, finite, non-zero and below 1 % of the largest radial probe displacement
if(TARGET lamina AND EXISTS /usr/bin/python3)
  add_test(NAME diag_lateral_run_np2 COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/diag/check_lateral_run.py
           $<TARGET_FILE:lamina> ${CMAKE_SOURCE_DIR}/data/tube.ini)
  set_tests_properties(diag_lateral_run_np2 PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2 TIMEOUT 600)
endif()
