# bench/gmres_cost.c: the cost of one FaCSI-GMRES iteration (docs/facsi.md "Cost of one GMRES iteration";
# bench/gmres_cost.sh runs it). The test runs it on a tiny tube on 1 and 2 ranks with --reps 2 and checks
# the output (tests/gmres_cost/check_gmres_cost.py): the tables parse, the 12 block non-zero counts sum to
# the monolithic J's la_mat_num_global_nonzeros and agree between 1 and 2 ranks, every pass count names a
# source line found in precond/facsi.c. No timing is asserted.
if(TARGET lamina_solver)
  lamina_add_exe(gmres_cost SOURCES ${CMAKE_SOURCE_DIR}/bench/gmres_cost.c LIBS lamina_solver)
  target_compile_definitions(gmres_cost PRIVATE GC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_test(NAME gmres_cost COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/gmres_cost/check_gmres_cost.py
           ${MPIEXEC_EXECUTABLE} $<TARGET_FILE:gmres_cost> ${CMAKE_SOURCE_DIR}/data/tube.ini)
  set_tests_properties(gmres_cost PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2 TIMEOUT 300)
endif()
