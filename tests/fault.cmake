# Input limits and fault injection (docs/running.md "Input limits", "Memory check", "Exit status"):
# the memory estimator (unit test) and tests/fault/run_faults.py, a table of hostile inputs run through
# `lamina run` on 1 and 2 ranks, each checked for its exit status, message and time to exit, plus a
# SIGKILL of a 2-rank run while it writes XDMF/HDF5 steps (CI: about 2-3 minutes on 2 cores).
lamina_test(NAME fault_ufile EXE test_ufile SOURCES fault/test_ufile.c LIBS lamina_util LABELS serial)
lamina_test(NAME fault_memcheck EXE test_memcheck SOURCES fault/test_memcheck.c LIBS lamina_fsi LABELS serial)
# The output-directory lock (core/io/outlock.c, docs/running.md "Output-directory lock"): no MPI, forks
lamina_test(NAME fault_outlock EXE test_outlock SOURCES fault/test_outlock.c LIBS lamina_io LABELS serial)
# h5_readback: reads back every dataset an XDMF file lists (the SIGKILL case of run_faults.py)
lamina_add_exe(h5_readback SOURCES fault/h5_readback.c LIBS lamina_io)
if(TARGET lamina AND EXISTS /usr/bin/python3)
  add_test(NAME fault_inputs COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fault/run_faults.py
           $<TARGET_FILE:lamina> $<TARGET_FILE:h5_readback> ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/fault)
  set_tests_properties(fault_inputs PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2 TIMEOUT 900)
endif()
# The chaos test (issue 21; docs/running.md "Output-directory lock", "Checkpoint and restart"): a 2-rank run of
# 200 steps SIGKILLed 20 times at random moments (half of them aimed at checkpoint writes and XDMF steps) and
# restarted with --restart latest --force until done: its final checkpoint equals the uninterrupted run's bit for
# bit, steps.csv / newton.csv / the probes equal the reference's rows (timing columns aside), the XDMF lists the
# same steps and every dataset reads back, no temporary file is left (tests/fault/chaos.py).
if(TARGET lamina AND EXISTS /usr/bin/python3)
  add_test(NAME fault_chaos_np2 COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fault/chaos.py
           $<TARGET_FILE:lamina> $<TARGET_FILE:h5_readback> ${CMAKE_CURRENT_BINARY_DIR}/chaos)
  set_tests_properties(fault_chaos_np2 PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    PROCESSORS 2 TIMEOUT 1500)
endif()
