# Checkpoint/restart and signals of `lamina run` (docs/checkpoint-format.md, docs/running.md "Signals"):
# 2N steps = N + restart + N on 1 and 2 ranks (1e-12, identical iteration counts, no gap or duplicate
# output row); a 2-rank checkpoint restarted on 1 rank; SIGTERM mid-run -> checkpoint, exit 3, restart
# reproduces the run; truncated / foreign / missing checkpoints refused with exit 2 on all ranks.
# TAWSS/OSI (output.cycle) across a restart inside a cycle equal the uninterrupted run (fsi/post.h).
# restart_zerod: the same 2N = N + N equality with an RCR outlet (its 0D state is in the checkpoint).
if(TARGET lamina)
  set(LAMINA_RESTART_CHECK /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/restart/check_restart.py
      $<TARGET_FILE:lamina> ${CMAKE_SOURCE_DIR}/data/tube.ini)
  foreach(t "equal;1" "equal;2" "zerod;2" "ranks;2" "sigterm;2" "sigusr1;2" "refuse;2" "tawss;2")
    list(GET t 0 mode)
    list(GET t 1 np)
    set(name restart_${mode})
    if(mode STREQUAL "equal")
      set(name restart_equal_np${np})
    endif()
    add_test(NAME ${name} COMMAND ${LAMINA_RESTART_CHECK} ${mode} ${np})
    set_tests_properties(${name} PROPERTIES ENVIRONMENT
      "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2 TIMEOUT 900)
  endforeach()
endif()
# A restart checks the outputs it continues (docs/running.md "Checkpoint and restart", issue 21): refuse =
# a missing or short steps.csv / newton.csv / probe, a missing or non-HDF5 XDMF step file: exit status 2
# naming the file and the checkpoint's step, nothing changed; continue = torn rows, a missing index, a stale
# step file: the outputs equal the uninterrupted run's; sigkill = a 2-rank run SIGKILLed 3 times and
# restarted with --restart latest: every output one run's (no gap, no duplicate, XDMF = probe times).
if(TARGET lamina)
  foreach(mode refuse continue sigkill)
    add_test(NAME restart_outputs_${mode} COMMAND /usr/bin/python3
             ${CMAKE_CURRENT_SOURCE_DIR}/restart/check_restart_outputs.py $<TARGET_FILE:lamina> ${mode})
    set_tests_properties(restart_outputs_${mode} PROPERTIES ENVIRONMENT
      "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2 TIMEOUT 900)
  endforeach()
endif()
