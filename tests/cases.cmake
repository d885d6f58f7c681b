# The shipped case files of the paper's sections 4.2 and 4.3 (paper level, and two of the physiological-load
# variants) and data/tube_flow.ini (a flow-rate inlet)
# (docs/cases.md) each run a few steps on 2 ranks:
# every step converges with at most 4 Newton iterations, no retry, finite flow rates and pressure drop
# (tests/cases/check_case.py).
if(TARGET lamina)
  foreach(case stenosis_case1 stenosis_case2 stenosis_case3 stenosis_case4 stented tube_flow stenosis_case4_physiological
               stented_physiological)
    add_test(NAME case_${case}_np2 COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cases/check_case.py
             $<TARGET_FILE:lamina> ${CMAKE_SOURCE_DIR}/data/${case}.ini 2 2 case_${case})
    set_tests_properties(case_${case}_np2 PROPERTIES ENVIRONMENT
      "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2 TIMEOUT 900 LABELS "cases")
  endforeach()
endif()
