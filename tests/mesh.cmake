# mesh module tests (tests/mesh/test_mesh.c): tube generator, Gmsh reader (runs gmsh), bad inputs.
lamina_test(NAME mesh_tube EXE test_mesh SOURCES mesh/test_mesh.c LIBS lamina_mesh ARGS tube LABELS serial)
lamina_test(NAME mesh_gmsh EXE test_mesh ARGS gmsh LABELS serial)
lamina_test(NAME mesh_bad_inputs EXE test_mesh ARGS bad LABELS serial)
# stenosis / stented generators (tests/mesh/test_stenosis.c) and the Gmsh stenosis (data/meshes/stenosis.geo).
lamina_test(NAME mesh_stenosis EXE test_stenosis SOURCES mesh/test_stenosis.c LIBS lamina_mesh ARGS stenosis LABELS serial)
lamina_test(NAME mesh_stented EXE test_stenosis ARGS stented LABELS serial)
lamina_test(NAME mesh_stenosis_gmsh EXE test_stenosis ARGS gmsh LABELS serial)
# a short `lamina run` of the tiny stenosis case (tests/mesh/stenosis_run.ini) on 1 and 2 ranks, and
# `lamina mesh` of the stented variant (the generator prints the achieved stenosis: 0 for stented).
set(LAMINA_STENOSIS_RUN ${CMAKE_CURRENT_SOURCE_DIR}/mesh/stenosis_run.ini)
add_test(NAME mesh_stenosis_run_1rank COMMAND $<TARGET_FILE:lamina> run ${LAMINA_STENOSIS_RUN}
  -s output.directory=out/stenosis_run_1)
add_test(NAME mesh_stenosis_run_2ranks COMMAND ${LAMINA_MPIEXEC} -n 2 $<TARGET_FILE:lamina> run ${LAMINA_STENOSIS_RUN}
  -s output.directory=out/stenosis_run_2)
set_tests_properties(mesh_stenosis_run_2ranks PROPERTIES PROCESSORS 2)
add_test(NAME mesh_stented_cli COMMAND sh -c "$<TARGET_FILE:lamina> mesh ${LAMINA_STENOSIS_RUN} -s mesh.type=stented \
  -s output.directory=out/stented_mesh 2>&1 | grep 'stented mesh: area stenosis 0.00 %' >/dev/null")
set_tests_properties(mesh_stenosis_run_1rank mesh_stenosis_run_2ranks mesh_stented_cli PROPERTIES ENVIRONMENT
  "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
# bad plaque keys: exit status 2 on both ranks with the message naming the keys and what is allowed
set(LAMINA_STEN_STATUS ${CMAKE_CURRENT_SOURCE_DIR}/provenance/expect_status.sh)
add_test(NAME mesh_stenosis_bad_plaque COMMAND ${LAMINA_STEN_STATUS} 2
  "plaque_center = 5\\.5 with plaque_length = 2 puts the plaque outside the tube \\(length = 6\\); allowed"
  ${LAMINA_MPIEXEC} -n 2 $<TARGET_FILE:lamina> mesh ${LAMINA_STENOSIS_RUN} -s mesh.plaque_center=5.5 -s output.directory=mesh_stenosis_bad_plaque)
add_test(NAME mesh_stenosis_bad_thickness COMMAND ${LAMINA_STEN_STATUS} 2
  "type = stenosis: plaque_thickness = 0\\.2 closes the lumen \\(radius = 0\\.18\\); allowed: plaque_thickness < radius"
  $<TARGET_FILE:lamina> mesh ${LAMINA_STENOSIS_RUN} -s mesh.plaque_thickness=0.2 -s output.directory=mesh_stenosis_bad_thickness)
add_test(NAME mesh_stenosis_bad_angle COMMAND ${LAMINA_STEN_STATUS} 2 "plaque_angle.*400"
  $<TARGET_FILE:lamina> mesh ${LAMINA_STENOSIS_RUN} -s mesh.plaque_angle=400 -s output.directory=mesh_stenosis_bad_angle)
set_tests_properties(mesh_stenosis_bad_plaque mesh_stenosis_bad_thickness mesh_stenosis_bad_angle PROPERTIES ENVIRONMENT
  "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
