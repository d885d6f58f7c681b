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
  # flow-rate sections (fsi/profile.h): the profiles on built face sets (flux -1, poisson vs parabolic and vs the
  # elliptic exact solution, parabolic refused on an ellipse), the measured inlet flux against a sine2 Q(t) on 1
  # and 2 ranks, poisson vs parabolic on the tube section under refinement, the Jacobian with a flow_rate inlet
  lamina_test(NAME fsi_flowrate_unit EXE test_flowrate SOURCES fsi/test_flowrate.c LIBS lamina_solver RANKS 1 ARGS unit)
  lamina_test(NAME fsi_flowrate_flux EXE test_flowrate RANKS 1 ARGS flux)
  lamina_test(NAME fsi_flowrate_flux_2ranks EXE test_flowrate RANKS 2 ARGS flux)
  lamina_test(NAME fsi_flowrate_tube EXE test_flowrate RANKS 2 ARGS tube)
  lamina_test(NAME fsi_jacobian_fd_flowrate EXE test_fsi RANKS 1 ARGS fd boundary.inlet.condition=flow_rate
              boundary.inlet.flow=3)
  lamina_test(NAME fsi_jacobian_fd_flowrate_2ranks EXE test_fsi RANKS 2 ARGS fd boundary.inlet.condition=flow_rate
              boundary.inlet.profile=poisson)
  set_tests_properties(fsi_norms_1 fsi_norms_2 PROPERTIES FIXTURES_SETUP fsi_norms)
  set_tests_properties(fsi_ranks_compare PROPERTIES FIXTURES_REQUIRED fsi_norms)
endif()
