# Boundary loading (docs/waveforms.md, docs/registry.md "Waveforms", docs/output.md "steps.csv"):
# test_load gauge: [fluid] reference_pressure, p = p_ref -> d_s = 0; p_ref + dp = the absolute run with dp.
# test_load waveform: CSV header units against the solver-unit file; pulse impulse = amplitude x duration at three dt, ramp values and C1, the periodic
# coronary CSV on the outlet; flux: Poiseuille flow rate exact on the N-gon and second order, mean
# pressure, 1 and 2 ranks; ends: equal sine2 on both ends -> Q_in = Q_out, mid-section u_z ~ 0.
# check_load.py coronary: `lamina run` with the periodic coronary waveforms on both ends (ramp 0.05 s);
# waveforms: data/waveforms/*.csv equal the output of scripts/make_waveforms.py.
if(TARGET lamina_solver AND EXISTS ${CMAKE_SOURCE_DIR}/fsi/flux.h)
  lamina_test(NAME load_waveform EXE test_load SOURCES load/test_load.c LIBS lamina_solver RANKS 1 ARGS waveform)
  lamina_test(NAME load_flux EXE test_load RANKS 1 ARGS flux)
  lamina_test(NAME load_flux_2ranks EXE test_load RANKS 2 ARGS flux)
  lamina_test(NAME load_ends EXE test_load RANKS 1 ARGS ends)
  lamina_test(NAME load_gauge EXE test_load RANKS 1 ARGS gauge)
  lamina_test(NAME load_gauge_2ranks EXE test_load RANKS 2 ARGS gauge)
  lamina_test(NAME load_ends_refine EXE test_load RANKS 1 ARGS ends_refine LABELS long)
endif()
add_test(NAME load_waveform_files COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/make_waveforms.py --check
         ${CMAKE_SOURCE_DIR}/data/waveforms)
if(TARGET lamina)
  add_test(NAME load_coronary_run COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/load/check_load.py
           $<TARGET_FILE:lamina> ${CMAKE_SOURCE_DIR}/data/tube.ini ${CMAKE_SOURCE_DIR}/data/waveforms)
  # check_gauge.py: [fluid] reference_pressure through `lamina run`, steps.csv and XDMF against the absolute run
  lamina_add_exe(h5_stats SOURCES load/h5_stats.c LIBS lamina_io)
  add_test(NAME load_gauge_run COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/load/check_gauge.py
           $<TARGET_FILE:lamina> $<TARGET_FILE:h5_stats> ${CMAKE_SOURCE_DIR}/data/tube.ini)
  set_tests_properties(load_gauge_run PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TIMEOUT 300)
  set_tests_properties(load_coronary_run PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TIMEOUT 300)
endif()
