# io: XDMF/HDF5 writer + CSV logs. test_io writes into its own directory per rank count;
# check_xdmf.py (Debian's /usr/bin/python3 with python3-h5py, python3-meshio, python3-numpy)
# reads both outputs back with h5py and meshio, checks them against the analytic fields and
# against each other.
lamina_test(NAME io_xdmf_1rank EXE test_io SOURCES io/test_io.c LIBS lamina_io RANKS 1
            ARGS io_out_r1)
lamina_test(NAME io_xdmf_2ranks EXE test_io RANKS 2 ARGS io_out_r2)
add_test(NAME io_xdmf_check
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/io/check_xdmf.py io_out_r1:1 io_out_r2:2)
set_tests_properties(io_xdmf_check PROPERTIES
  DEPENDS "io_xdmf_1rank;io_xdmf_2ranks"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  ENVIRONMENT
  "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1;LAMINA_SOURCE_DIR=${CMAKE_SOURCE_DIR};LAMINA_BINARY_DIR=${CMAKE_BINARY_DIR}")
