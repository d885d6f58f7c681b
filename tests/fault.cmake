# Input limits and fault injection (docs/running.md "Input limits", "Memory check", "Exit status"):
# the memory estimator (unit test) and tests/fault/run_faults.py, a table of hostile inputs run through
# `lamina run` on 1 and 2 ranks, each checked for its exit status, message and time to exit, plus a
# SIGKILL of a 2-rank run while it writes XDMF/HDF5 steps (CI: about 2-3 minutes on 2 cores).
lamina_test(NAME fault_memcheck EXE test_memcheck SOURCES fault/test_memcheck.c LIBS lamina_fsi LABELS serial)
