# The periodic state of time.cycles (solver/cycles.h, docs/running.md "Periodic state"): the tracker on
# synthetic signals (the change of every cycle against its closed form, the first periodic cycle, the
# checkpoint round trip mid-cycle), and a short coarse run that becomes periodic (tests/cycles/check_periodic.py:
# the run ends at the first cycle with change <= time.periodicity, the changes fall, a restart inside a
# cycle writes the same cycles.csv).
if(TARGET lamina_solver)
  lamina_test(NAME cycles_tracker EXE test_cycles SOURCES cycles/test_cycles.c LIBS lamina_solver RANKS 1)
endif()
if(TARGET lamina)
  add_test(NAME cycles_periodic_run COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cycles/check_periodic.py
           $<TARGET_FILE:lamina> ${CMAKE_CURRENT_BINARY_DIR}/cycles_run)
  set_tests_properties(cycles_periodic_run PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    PROCESSORS 2 TIMEOUT 600)
endif()
