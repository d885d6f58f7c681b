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
  # 0D outlets (fsi/zerod.h, fsi/outlets.h): the monolithic Jacobian with each kind's rank-one term alpha v v^T
  # (the residual's P = alpha Q + beta differentiated by FD), on 1 and 2 ranks; Newton's quadratic convergence
  # through the FaCSI GMRES operator with the term (and the Woodbury-corrected fluid solve)
  set(LAMINA_RCR boundary.outlet.condition=rcr boundary.outlet.rp=500 boundary.outlet.c=1e-4 boundary.outlet.rd=2000)
  set(LAMINA_CORONARY boundary.outlet.condition=coronary boundary.outlet.ra=300 boundary.outlet.ram=500
      boundary.outlet.rv=800 boundary.outlet.ca=2e-5 boundary.outlet.cim=1e-4 boundary.outlet.pv=50
      boundary.outlet.waveform=sine2 boundary.outlet.amplitude=2000 boundary.outlet.duration=0.004)
  lamina_test(NAME zerod_models EXE test_zerod SOURCES fsi/test_zerod.c LIBS lamina_fsi lamina_precond LABELS serial)
  lamina_test(NAME fsi_jacobian_fd_resistance EXE test_fsi RANKS 1 ARGS fd boundary.outlet.condition=resistance
              boundary.outlet.r=1000 boundary.outlet.pd=10)
  lamina_test(NAME fsi_jacobian_fd_rcr EXE test_fsi RANKS 1 ARGS fd ${LAMINA_RCR})
  lamina_test(NAME fsi_jacobian_fd_rcr_2ranks EXE test_fsi RANKS 2 ARGS fd ${LAMINA_RCR})
  lamina_test(NAME fsi_jacobian_fd_coronary EXE test_fsi RANKS 1 ARGS fd ${LAMINA_CORONARY})
  lamina_test(NAME fsi_newton_rcr EXE test_fsi RANKS 1 ARGS newton ${LAMINA_RCR})
  # normal-only tissue support (robin_components = normal) on the outer wall, with the fd case's k_s, c_s
  lamina_test(NAME fsi_jacobian_fd_robin_normal EXE test_fsi RANKS 1 ARGS fd boundary.outer_wall.robin_components=normal)
  # prestress (fsi/prestress.h): prestress = load leaves d_s = 0; the geometric stiffness in the FD Jacobian
  lamina_test(NAME fsi_prestress EXE test_prestress SOURCES fsi/test_prestress.c LIBS lamina_solver RANKS 1)
  lamina_test(NAME fsi_prestress_2ranks EXE test_prestress RANKS 2)
  lamina_test(NAME fsi_jacobian_fd_prestress EXE test_fsi RANKS 1 ARGS fd wall.prestress_pressure=1e5
              wall.prestress_geometric=true)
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
