# Derived outputs (fsi/post.h, docs/output.md "Derived fields"; docs/verification-physics.md "Derived outputs"):
# the symmetric 3x3 eigen-solver, the TAWSS/OSI accumulator against a closed form, the wall strain of the
# interpolated Lame solution and the WSS of interpolated Poiseuille flow (convergence orders), the WSS on
# 2 ranks (interface triangles whose fluid tet lives on the other rank).
if(TARGET lamina_fsi AND EXISTS ${CMAKE_SOURCE_DIR}/fsi/post.h)
  lamina_test(NAME post_eig EXE test_post SOURCES post/test_post.c LIBS lamina_fsi RANKS 1 ARGS eig)
  lamina_test(NAME post_cycle EXE test_post RANKS 1 ARGS cycle)
  lamina_test(NAME post_cycle_input EXE test_post RANKS 1 ARGS input)
  lamina_test(NAME post_strain_lame EXE test_post RANKS 1 ARGS strain)
  lamina_test(NAME post_wss_poiseuille EXE test_post RANKS 1 ARGS wss)
  lamina_test(NAME post_wss_poiseuille_np2 EXE test_post RANKS 2 ARGS wss partition.method=block)
endif()
