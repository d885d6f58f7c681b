# The lamina program: --version/--help, a successful `lamina mesh` on 1 and 2 ranks checked with an
# independent reader, and bad input of every documented kind giving its message and a non-zero exit
# on all ranks together (expect_fail.sh also fails on a timeout, i.e. a rank left waiting).
set(LAMINA_CLI_FAIL ${CMAKE_CURRENT_SOURCE_DIR}/cli/expect_fail.sh)
set(LAMINA_TUBE ${CMAKE_SOURCE_DIR}/data/tube.ini)
set(LAMINA_MPIRUN ${MPIEXEC_EXECUTABLE} --oversubscribe)
function(lamina_cli_test name)
  add_test(NAME ${name} COMMAND ${ARGN})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()
lamina_cli_test(cli_version sh -c "$<TARGET_FILE:lamina> --version | grep -Eq '^lamina ${PROJECT_VERSION} [(]git ([0-9a-f]{12}(-dirty)?|unknown)[)]$'")
lamina_cli_test(cli_help sh -c "$<TARGET_FILE:lamina> mesh --help | grep -q 'usage: lamina mesh'")
lamina_cli_test(cli_help_run sh -c "$<TARGET_FILE:lamina> run --help | grep -q -- '--restart PATH|latest' && $<TARGET_FILE:lamina> run --help | grep -q 'exit status'")
lamina_cli_test(cli_help_main sh -c "$<TARGET_FILE:lamina> --help | grep -q 'solver.type = facsi' && $<TARGET_FILE:lamina> help run | grep -q 'usage: lamina run'")
# Exit statuses (docs/running.md "Exit status"): 2 for every usage or input error of the command line
# or the data file, on 1 and 2 ranks; 1 for a failure after the input was accepted; the message is
# the cause alone (no C trace) unless the log level is debug.
set(LAMINA_CLI_STATUS ${CMAKE_CURRENT_SOURCE_DIR}/provenance/expect_status.sh)
lamina_cli_test(cli_exit_unknown_option ${LAMINA_CLI_STATUS} 2 "^lamina: error: unknown option '-x'"
  $<TARGET_FILE:lamina> mesh ${LAMINA_TUBE} -x -s output.directory=cli_exit_unknown_option)
lamina_cli_test(cli_exit_no_datafile ${LAMINA_CLI_STATUS} 2 "no data file" $<TARGET_FILE:lamina> mesh)
lamina_cli_test(cli_exit_missing_datafile ${LAMINA_CLI_STATUS} 2 "nonexistent\\.ini" $<TARGET_FILE:lamina> mesh nonexistent.ini)
lamina_cli_test(cli_exit_unknown_key ${LAMINA_CLI_STATUS} 2 "^lamina: error: -s mesh.colour=red: .*unknown key"
  $<TARGET_FILE:lamina> mesh ${LAMINA_TUBE} -s mesh.colour=red -s output.directory=cli_exit_unknown_key)
lamina_cli_test(cli_exit_bad_value_2ranks ${LAMINA_CLI_STATUS} 2 "poisson.*0\\.5"
  ${LAMINA_MPIRUN} -n 2 $<TARGET_FILE:lamina> mesh ${LAMINA_TUBE} -s wall.poisson=0.5 -s output.directory=cli_exit_bad_value_2ranks)
lamina_cli_test(cli_exit_run_bad_key ${LAMINA_CLI_STATUS} 2 "unknown key"
  $<TARGET_FILE:lamina> run ${LAMINA_TUBE} -s time.colour=red -s output.directory=cli_exit_run_bad_key)
lamina_cli_test(cli_exit_unknown_command ${LAMINA_CLI_STATUS} 2 "unknown command" $<TARGET_FILE:lamina> frobnicate)
lamina_cli_test(cli_exit_missing_mesh_2ranks ${LAMINA_CLI_STATUS} 2 "^lamina: error: cannot open the mesh file .*nonexistent\\.msh"
  ${LAMINA_MPIRUN} -n 2 $<TARGET_FILE:lamina> mesh ${CMAKE_CURRENT_SOURCE_DIR}/cli/gmsh.ini -s mesh.file=nonexistent.msh
  -s output.directory=cli_exit_missing_mesh)
lamina_cli_test(cli_debug_trace env LAMINA_LOG_LEVEL=debug ${LAMINA_CLI_STATUS} 2
  "from lamina_cmd_load_config [(].*cmd_mesh\\.c:[0-9]+[)]" $<TARGET_FILE:lamina> mesh ${LAMINA_TUBE} -s mesh.colour=red -s output.directory=cli_debug_trace)
lamina_cli_test(cli_no_command ${LAMINA_CLI_FAIL} "usage: lamina" $<TARGET_FILE:lamina>)
lamina_cli_test(cli_unknown_command ${LAMINA_CLI_FAIL} "unknown command 'frobnicate'" $<TARGET_FILE:lamina> frobnicate)
lamina_cli_test(cli_missing_datafile ${LAMINA_CLI_FAIL} "nonexistent.ini" $<TARGET_FILE:lamina> mesh nonexistent.ini)
lamina_cli_test(cli_unknown_key ${LAMINA_CLI_FAIL} "unknown key.*colour"
  $<TARGET_FILE:lamina> mesh ${LAMINA_TUBE} -s mesh.colour=red -s output.directory=cli_unknown_key)
lamina_cli_test(cli_poisson_half ${LAMINA_CLI_FAIL} "poisson.*0\\.5"
  ${LAMINA_MPIRUN} -n 2 $<TARGET_FILE:lamina> mesh ${LAMINA_TUBE} -s wall.poisson=0.5 -s output.directory=cli_poisson_half)
lamina_cli_test(cli_negative_thickness ${LAMINA_CLI_FAIL} "thickness.*-0\\.01"
  $<TARGET_FILE:lamina> mesh ${LAMINA_TUBE} -s membrane.thickness=-0.01 -s output.directory=cli_negative_thickness)
lamina_cli_test(cli_dt_zero ${LAMINA_CLI_FAIL} "dt.*0"
  $<TARGET_FILE:lamina> mesh ${LAMINA_TUBE} -s time.dt=0 -s output.directory=cli_dt_zero)
lamina_cli_test(cli_missing_mesh ${LAMINA_CLI_FAIL} "nonexistent\\.msh"
  ${LAMINA_MPIRUN} -n 2 $<TARGET_FILE:lamina> mesh ${CMAKE_CURRENT_SOURCE_DIR}/cli/gmsh.ini -s mesh.file=nonexistent.msh
  -s output.directory=cli_missing_mesh)
lamina_cli_test(cli_truncated_mesh ${LAMINA_CLI_FAIL} "truncated\\.msh"
  ${LAMINA_MPIRUN} -n 2 $<TARGET_FILE:lamina> mesh ${CMAKE_CURRENT_SOURCE_DIR}/cli/gmsh.ini
  -s mesh.file=${CMAKE_CURRENT_SOURCE_DIR}/cli/truncated.msh -s output.directory=cli_truncated_mesh)
lamina_cli_test(cli_inverted_element ${LAMINA_CLI_FAIL} "negative volume|inverted"
  ${LAMINA_MPIRUN} -n 2 $<TARGET_FILE:lamina> mesh ${CMAKE_CURRENT_SOURCE_DIR}/cli/gmsh.ini
  -s mesh.file=${CMAKE_CURRENT_SOURCE_DIR}/cli/inverted.msh -s output.directory=cli_inverted_element)
foreach(np 1 2)
  lamina_cli_test(cli_mesh_np${np} ${LAMINA_MPIRUN} -n ${np} $<TARGET_FILE:lamina> mesh ${LAMINA_TUBE}
    -s output.directory=cli_mesh_np${np} -s mesh.stats=true)
  set_tests_properties(cli_mesh_np${np} PROPERTIES FIXTURES_SETUP cli_mesh_np${np})
  lamina_cli_test(cli_mesh_np${np}_read /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_mesh_output.py
    cli_mesh_np${np} ${np} ${LAMINA_TUBE})
  set_tests_properties(cli_mesh_np${np}_read PROPERTIES FIXTURES_REQUIRED cli_mesh_np${np})
endforeach()
