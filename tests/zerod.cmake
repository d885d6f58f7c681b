# 0D outlets through `lamina run` (fsi/zerod.h, fsi/outlets.h; docs/formulation-fluid.md "0D outlets"): a Gmsh
# tube with an RCR and a coronary outlet, 1 and 2 ranks; the written 0D states and pressures equal independent
# BDF recurrences of the circuits driven by the written flows (check_zerod_run.py); an RCR outlet on a rigid tube
# with a flow-rate inlet against the analytic solution (check_rcr_analytic.py). The models alone, the
# Jacobian and restart: tests/fsi.cmake (zerod_models, fsi_jacobian_fd_*), tests/restart.cmake (restart_zerod).
if(TARGET lamina)
  foreach(np 1 2)
    add_test(NAME zerod_run_np${np} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/zerod/check_zerod_run.py
             $<TARGET_FILE:lamina> ${CMAKE_CURRENT_SOURCE_DIR}/zerod/tube3_zerod.ini ${np})
    set_tests_properties(zerod_run_np${np} PROPERTIES ENVIRONMENT
      "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS ${np} TIMEOUT 900)
  endforeach()
  # an RCR outlet on a rigid tube with a constant flow-rate inflow against the analytic P(t): BDF order >= 1.9
  add_test(NAME zerod_rcr_analytic COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/zerod/check_rcr_analytic.py
           $<TARGET_FILE:lamina> ${CMAKE_SOURCE_DIR}/data/tube.ini)
  set_tests_properties(zerod_rcr_analytic PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TIMEOUT 900)
endif()
