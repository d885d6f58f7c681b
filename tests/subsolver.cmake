# Sub-solver interface (precond/subsolver.h, docs/facsi.md "Sub-solvers"): every kind against the exact solve of
# S, G and F on 1, 2 and 3 ranks, the registry's refusals, an externally registered kind, auto's choice, the
# [facsi] BLOCK.KIND.OPTION keys.
if(TARGET lamina_precond)
  lamina_add_exe(test_subsolver SOURCES subsolver/test_subsolver.c LIBS lamina_solver)
  lamina_test(NAME subsolver_np1 EXE test_subsolver RANKS 1)
  lamina_test(NAME subsolver_np2 EXE test_subsolver RANKS 2)
  lamina_test(NAME subsolver_np3 EXE test_subsolver RANKS 3)
endif()
