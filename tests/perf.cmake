# The performance defaults give the same answer (issue "Performance"): probe u_r of data/tube.ini at
# 2/4/6/8 ms within 1e-4 of the peak of the previous defaults (refinement 1), and preconditioner reuse gives
# the same Newton iterates to the GMRES tolerance (tests/perf/check_answer.py). Timings are measured by
# bench/perf.sh, not here. perf_distributed_np4: the default on 4 ranks (hypre for every block) against the default
# on 2 ranks (exact S and G), probe within 1e-5 of the peak.
if(TARGET lamina)
  foreach(mode answer reuse chord)
    add_test(NAME perf_${mode}_np2 COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/perf/check_answer.py
             $<TARGET_FILE:lamina> ${CMAKE_SOURCE_DIR}/data/tube.ini ${mode} 2)
    set_tests_properties(perf_${mode}_np2 PROPERTIES ENVIRONMENT
      "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2 TIMEOUT 1200)
  endforeach()
  # the distributed sub-solvers give the exact factors' answer (docs/facsi.md "auto"): 2 ranks against 4
  add_test(NAME perf_distributed_np4 COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/perf/check_answer.py
           $<TARGET_FILE:lamina> ${CMAKE_SOURCE_DIR}/data/tube.ini distributed 4)
  set_tests_properties(perf_distributed_np4 PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2 TIMEOUT 1200)
  # auto falls back to cholesky_schur when hypre cannot set up S (the stented case on 4 ranks; ~40 s: label long)
  add_test(NAME perf_fallback_np4 COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/perf/check_answer.py
           $<TARGET_FILE:lamina> ${CMAKE_SOURCE_DIR}/data/stented.ini fallback 4)
  set_tests_properties(perf_fallback_np4 PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1" LABELS long
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2 TIMEOUT 1200)
endif()
