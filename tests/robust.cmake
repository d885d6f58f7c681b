# Robust solves (docs/running.md "Robust solves"): variable-step BDF2 order (serial), and through
# `lamina run`: the steady run converges (scaled Newton test at the round-off floor), the GMRES breakdown
# of wall.young = 1e-10 is recognised as such, a forced failure is retried with a cut time step and the
# run finishes with the retries in steps.csv, a tiny mesh on more ranks than it can use exits cleanly,
# the retry keys (time.max_cuts, newton.stagnation, solver.retry_rebuild) change that behaviour as documented,
# an inverted ALE map stops with a message naming step, element, region, centroid and a hint,
# and the Gmsh tube of tests/mesh/cylinder.geo with backflow stabilisation (tests/robust/cylinder.ini) runs
# every step to the end without a retry (label `long`: several minutes, outside the CI command; run it
# with `ctest -L long`).
lamina_test(NAME robust_bdf2_variable EXE test_timeint_variable SOURCES robust/test_timeint_variable.c
            LIBS lamina_fsi LABELS serial)
if(TARGET lamina AND EXISTS /usr/bin/python3)
  set(LAMINA_ROBUST_CHECK /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/robust/check_robust.py $<TARGET_FILE:lamina>
      ${CMAKE_SOURCE_DIR}/data/tube.ini)
  foreach(t "steady;2;900" "young;2;1200" "retry;1;600" "keys;1;600" "ale;2;300" "ranks;8;120")
    list(GET t 0 mode)
    list(GET t 1 np)
    list(GET t 2 limit)
    add_test(NAME robust_${mode} COMMAND ${LAMINA_ROBUST_CHECK} ${mode})
    set_tests_properties(robust_${mode} PROPERTIES ENVIRONMENT
      "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS ${np} TIMEOUT ${limit})
  endforeach()
  # soak: 300 steps of a periodic physiological load, zero retries (label `soak`; in CI, about a minute)
  add_test(NAME robust_soak COMMAND ${LAMINA_ROBUST_CHECK} soak ${CMAKE_CURRENT_SOURCE_DIR}/robust/soak.ini)
  set_tests_properties(robust_soak PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2 TIMEOUT 900 LABELS soak)
  find_program(LAMINA_GMSH gmsh)
  if(LAMINA_GMSH)
    add_test(NAME robust_gmsh COMMAND ${LAMINA_ROBUST_CHECK} gmsh ${CMAKE_SOURCE_DIR}/tests/mesh/cylinder.geo
             ${CMAKE_CURRENT_SOURCE_DIR}/robust/cylinder.ini)
    set_tests_properties(robust_gmsh PROPERTIES ENVIRONMENT
      "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1;PATH=$ENV{PATH}"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2 TIMEOUT 3600 LABELS long)
  endif()
endif()
