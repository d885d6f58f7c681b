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
# WSS of a solved Poiseuille flow (not interpolated): a rigid short tube driven by a constant pressure
# difference to the steady state with 16, 24 and 40 facets; 4 mu Q / (pi R^3) within 1 % at 40,
# the error decreasing (tests/post/check_wss_solve.py).
if(TARGET lamina)
  add_test(NAME post_wss_solve_np2 COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/post/check_wss_solve.py
           $<TARGET_FILE:lamina> ${CMAKE_SOURCE_DIR}/data/tube.ini 2 16 24 40)
  set_tests_properties(post_wss_solve_np2 PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2 TIMEOUT 1500)
  # the same tube with a flow-rate inlet (condition = flow_rate, the default parabolic profile, fsi/profile.h):
  # measured Q = prescribed Q = 0.04 cm^3/s to 1e-6 and the WSS within 1 % of 4 mu Q / (pi R^3) at 40 facets
  add_test(NAME post_wss_solve_flowrate_np2 COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/post/check_wss_solve.py
           $<TARGET_FILE:lamina> ${CMAKE_SOURCE_DIR}/data/tube.ini 2 16 40 --flow=0.04)
  set_tests_properties(post_wss_solve_flowrate_np2 PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2 TIMEOUT 1500)
endif()
