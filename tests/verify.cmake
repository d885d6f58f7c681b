# Foundation verification (issue 2): manufactured solutions through the whole distributed stack,
# 1 and 2 ranks, and 1-rank vs 2-rank agreement of the errors.
lamina_add_exe(test_mms SOURCES verify/test_mms.c
               LIBS lamina_dof lamina_fe lamina_la lamina_mesh lamina_partition lamina_util)
foreach(kind poisson elasticity surface)
  lamina_test(NAME mms_${kind}_np1 EXE test_mms RANKS 1 ARGS ${kind} mms_${kind}_np1.txt)
  lamina_test(NAME mms_${kind}_np2 EXE test_mms RANKS 2 ARGS ${kind} mms_${kind}_np2.txt)
  set_tests_properties(mms_${kind}_np1 PROPERTIES FIXTURES_SETUP mms_${kind}_np1)
  set_tests_properties(mms_${kind}_np2 PROPERTIES FIXTURES_SETUP mms_${kind}_np2)
  lamina_test(NAME mms_${kind}_np1_vs_np2 EXE test_mms ARGS compare mms_${kind}_np1.txt mms_${kind}_np2.txt)
  set_tests_properties(mms_${kind}_np1_vs_np2 PROPERTIES FIXTURES_REQUIRED "mms_${kind}_np1;mms_${kind}_np2")
endforeach()
