# registry: run-time names -> tags -> materials and boundary conditions (docs/registry.md).
# test_registry: the Gmsh mesh tests/registry/tube3.msh (two outlets, three wall layers) and its tables,
# the registry built from data files, every validation message, the legacy defaults of data/tube.ini,
# the waveforms. test_registry_dof: the tables and per-node face tags through dof on 1 and 2 ranks.
# fsi/ is compiled here from its three sources (registry, waveform, wall) so these tests do not need
# the whole lamina_fsi library.
set(LAMINA_REGISTRY_SOURCES ${CMAKE_SOURCE_DIR}/fsi/registry.c ${CMAKE_SOURCE_DIR}/fsi/waveform.c
    ${CMAKE_SOURCE_DIR}/fsi/wall.c ${CMAKE_SOURCE_DIR}/fsi/zerod.c ${CMAKE_SOURCE_DIR}/fsi/timeint.c)
if(TARGET lamina_config)
  lamina_test(NAME registry_mesh EXE test_registry SOURCES registry/test_registry.c ${LAMINA_REGISTRY_SOURCES}
              LIBS lamina_config lamina_mesh lamina_fe lamina_util ARGS mesh LABELS serial)
  lamina_test(NAME registry_build EXE test_registry ARGS build LABELS serial)
  lamina_test(NAME registry_errors EXE test_registry ARGS errors LABELS serial)
  lamina_test(NAME registry_defaults EXE test_registry ARGS defaults LABELS serial)
  lamina_test(NAME registry_waveform EXE test_registry ARGS waveform LABELS serial)
  lamina_test(NAME registry_dof_1rank EXE test_registry_dof SOURCES registry/test_registry_dof.c
              ${LAMINA_REGISTRY_SOURCES} LIBS lamina_dof lamina_partition lamina_mesh lamina_la lamina_config
              lamina_fe lamina_util RANKS 1)
  lamina_test(NAME registry_dof_2ranks EXE test_registry_dof RANKS 2)
endif()
# The registry through `lamina run`: a Gmsh mesh with two outlets and three named wall regions runs with
# per-region materials and per-outlet pressures (check_registry_run.py asserts both act).
if(TARGET lamina)
  foreach(np 1 2)
    add_test(NAME registry_run_np${np} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/registry/check_registry_run.py
             $<TARGET_FILE:lamina> ${CMAKE_CURRENT_SOURCE_DIR}/registry/tube3_run.ini ${np})
    set_tests_properties(registry_run_np${np} PROPERTIES ENVIRONMENT
      "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS ${np} TIMEOUT 900)
  endforeach()
endif()
