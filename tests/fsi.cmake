# fsi: the monolithic problem (fsi/fsi.h): Jacobian vs finite differences, Newton convergence,
# 1 vs 2 ranks, energy after the inlet pulse, the backflow stabilisation.
if(TARGET lamina_fsi AND EXISTS ${CMAKE_SOURCE_DIR}/fsi/fsi.h)
  lamina_test(NAME fsi_jacobian_fd EXE test_fsi SOURCES fsi/test_fsi.c LIBS lamina_solver RANKS 1 ARGS fd)
  lamina_test(NAME fsi_jacobian_fd_2ranks EXE test_fsi RANKS 2 ARGS fd)
  lamina_test(NAME fsi_newton EXE test_fsi RANKS 1 ARGS newton)
  # the linear-elastic extension with Jacobian stiffening (geometry.extension = elastic) in the coupled problem
  lamina_test(NAME fsi_fd_jacobian_elastic EXE test_fsi RANKS 1 ARGS fd geometry.extension=elastic)
  lamina_test(NAME fsi_newton_elastic EXE test_fsi RANKS 1 ARGS newton geometry.extension=elastic)
  lamina_test(NAME fsi_energy EXE test_fsi RANKS 1 ARGS energy)
  lamina_test(NAME fsi_norms_1 EXE test_fsi RANKS 1 ARGS norms fsi_norms_1.txt)
  lamina_test(NAME fsi_norms_2 EXE test_fsi RANKS 2 ARGS norms fsi_norms_2.txt)
  lamina_test(NAME fsi_ranks_compare EXE test_fsi ARGS compare fsi_norms_1.txt fsi_norms_2.txt)
  # backflow stabilisation (fsi/backflow.h): the kernel (FD Jacobian, energy identity, analytic load), and the
  # whole monolithic Jacobian with backflow on the inlet ([inlet] key) and on the outlet ([boundary outlet] key)
  lamina_test(NAME fsi_backflow_kernel EXE test_backflow SOURCES fsi/test_backflow.c LIBS lamina_fsi LABELS serial)
  lamina_test(NAME fsi_jacobian_fd_backflow EXE test_fsi RANKS 1 ARGS fd inlet.backflow=20 boundary.outlet.backflow=20)
  # the tangential form (boundary.NAME.backflow_form = tangential) in the monolithic Jacobian
  lamina_test(NAME fsi_jacobian_fd_backflow_tangential EXE test_fsi RANKS 1 ARGS fd inlet.backflow=20
              boundary.outlet.backflow=20 boundary.inlet.backflow_form=tangential boundary.outlet.backflow_form=tangential)
  # backflow_form = reversed (the sections' flow rates in the assembly; inertial or flipped by their sign)
  lamina_test(NAME fsi_jacobian_fd_backflow_reversed EXE test_fsi RANKS 1 ARGS fd inlet.backflow=20
              boundary.outlet.backflow=20 boundary.inlet.backflow_form=reversed boundary.outlet.backflow_form=reversed)
  # the surface-gradient regularisation (boundary.NAME.backflow_gradient, fsi/backflow.h) alone and with the
  # inertial term
  lamina_test(NAME fsi_jacobian_fd_backflow_gradient EXE test_fsi RANKS 1 ARGS fd boundary.inlet.backflow_gradient=20
              boundary.outlet.backflow_gradient=20)
  lamina_test(NAME fsi_jacobian_fd_backflow_gradient_inertial EXE test_fsi RANKS 1 ARGS fd inlet.backflow=20
              boundary.outlet.backflow=20 boundary.inlet.backflow_gradient=20 boundary.outlet.backflow_gradient=20)
  set_tests_properties(fsi_norms_1 fsi_norms_2 PROPERTIES FIXTURES_SETUP fsi_norms)
  set_tests_properties(fsi_ranks_compare PROPERTIES FIXTURES_REQUIRED fsi_norms)
endif()
