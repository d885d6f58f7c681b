# Install rules and the CMake/pkg-config packages (docs/hpc.md "Building on a cluster"):
#   <prefix>/lib/liblamina_<module>.a                 every module library (LAMINA_MODULE_LIBRARIES)
#   <prefix>/bin/lamina                               the program
#   <prefix>/include/lamina/lamina.h                  the umbrella header
#   <prefix>/include/lamina/<module>/*.h              util, mesh, fe, partition, dof, la, io (from core/), fsi,
#                                                     precond, solver: the headers' own "util/util.h"-style
#                                                     includes resolve with -I<prefix>/include/lamina
#   <prefix>/lib/cmake/Lamina/                        LaminaConfig.cmake, LaminaConfigVersion.cmake (SameMajorVersion),
#                                                     LaminaTargets.cmake (lamina::lamina, lamina::<module>),
#                                                     LaminaDependencies.cmake
#   <prefix>/lib/pkgconfig/lamina.pc
#   <prefix>/share/lamina/data/, .../examples/        the case files and examples/tube_driver.c
# The build tree is a package too: find_package(Lamina) with Lamina_DIR=<build dir>.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(LAMINA_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/Lamina)
set(LAMINA_INCLUDE_INSTALL_DIR ${CMAKE_INSTALL_INCLUDEDIR}/lamina)

install(TARGETS ${LAMINA_MODULE_LIBRARIES} lamina_all EXPORT LaminaTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET lamina)
  install(TARGETS lamina RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# headers: core/<module>/*.h -> include/lamina/<module>/, fsi|precond|solver/*.h -> include/lamina/<dir>/
install(DIRECTORY ${PROJECT_SOURCE_DIR}/core/ DESTINATION ${LAMINA_INCLUDE_INSTALL_DIR}
        FILES_MATCHING PATTERN "*.h")
foreach(dir fsi precond solver)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir} DESTINATION ${LAMINA_INCLUDE_INSTALL_DIR}
          FILES_MATCHING PATTERN "*.h")
endforeach()
install(FILES ${PROJECT_SOURCE_DIR}/include/lamina/lamina.h DESTINATION ${LAMINA_INCLUDE_INSTALL_DIR})

install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/lamina/data)
install(FILES ${PROJECT_SOURCE_DIR}/examples/CMakeLists.txt ${PROJECT_SOURCE_DIR}/examples/tube_driver.c
        DESTINATION ${CMAKE_INSTALL_DATADIR}/lamina/examples)

# ---- CMake package ----------------------------------------------------------------------------------------
# hints for LaminaConfig.cmake: how and where this build found its dependencies
set(LAMINA_CONFIG_TRILINOS_USE ${LAMINA_USE_TRILINOS_CONFIG})
if(LAMINA_TRILINOS_MODE STREQUAL "config")
  set(LAMINA_CONFIG_TRILINOS_USE ON)
  set(LAMINA_CONFIG_HINT_TRILINOS_DIR ${Trilinos_DIR})
elseif(LAMINA_TRILINOS_MODE STREQUAL "debian")
  set(LAMINA_CONFIG_TRILINOS_USE OFF)
  set(LAMINA_CONFIG_HINT_TRILINOS_INCLUDE ${TRILINOS_INCLUDE_DIR})
  get_filename_component(LAMINA_CONFIG_HINT_TRILINOS_LIBDIR "${TRILINOS_epetra_LIBRARY}" DIRECTORY)
endif()
set(LAMINA_CONFIG_HINT_METIS_INCLUDE ${METIS_INCLUDE_DIR})
get_filename_component(LAMINA_CONFIG_HINT_METIS_LIBDIR "${METIS_LIBRARY}" DIRECTORY)
set(LAMINA_CONFIG_HINT_HYPRE_INCLUDE ${HYPRE_INCLUDE_DIR})
get_filename_component(LAMINA_CONFIG_HINT_HYPRE_LIBDIR "${HYPRE_LIBRARY}" DIRECTORY)
set(LAMINA_CONFIG_HINT_SUITESPARSE_INCLUDE ${UMFPACK_INCLUDE_DIR})
set(LAMINA_CONFIG_HINT_SUITESPARSE_ROOT ${CHOLMOD_INCLUDE_ROOT})
get_filename_component(LAMINA_CONFIG_HINT_SUITESPARSE_LIBDIR "${UMFPACK_LIBRARY}" DIRECTORY)
set(LAMINA_CONFIG_HINT_HDF5_ROOT "${HDF5_ROOT}")

write_basic_package_version_file(${PROJECT_BINARY_DIR}/LaminaConfigVersion.cmake VERSION ${PROJECT_VERSION}
                                 COMPATIBILITY SameMajorVersion)
# installed package: paths relative to the prefix
set(LAMINA_CONFIG_DATA_DIR ${CMAKE_INSTALL_DATADIR}/lamina/data)
set(LAMINA_CONFIG_EXAMPLES_DIR ${CMAKE_INSTALL_DATADIR}/lamina/examples)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/LaminaConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/cmake-install/LaminaConfig.cmake
                              INSTALL_DESTINATION ${LAMINA_CMAKE_INSTALL_DIR}
                              PATH_VARS LAMINA_CONFIG_DATA_DIR LAMINA_CONFIG_EXAMPLES_DIR)
install(FILES ${PROJECT_BINARY_DIR}/cmake-install/LaminaConfig.cmake ${PROJECT_BINARY_DIR}/LaminaConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/LaminaDependencies.cmake
        DESTINATION ${LAMINA_CMAKE_INSTALL_DIR})
install(EXPORT LaminaTargets NAMESPACE lamina:: DESTINATION ${LAMINA_CMAKE_INSTALL_DIR})
# build-tree package: the sources' data and examples
set(LAMINA_CONFIG_DATA_DIR ${PROJECT_SOURCE_DIR}/data)
set(LAMINA_CONFIG_EXAMPLES_DIR ${PROJECT_SOURCE_DIR}/examples)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/LaminaConfig.cmake.in ${PROJECT_BINARY_DIR}/LaminaConfig.cmake
                              INSTALL_DESTINATION ${PROJECT_BINARY_DIR} INSTALL_PREFIX ${PROJECT_BINARY_DIR}
                              PATH_VARS LAMINA_CONFIG_DATA_DIR LAMINA_CONFIG_EXAMPLES_DIR)
configure_file(${PROJECT_SOURCE_DIR}/cmake/LaminaDependencies.cmake ${PROJECT_BINARY_DIR}/LaminaDependencies.cmake
               COPYONLY)
export(EXPORT LaminaTargets NAMESPACE lamina:: FILE ${PROJECT_BINARY_DIR}/LaminaTargets.cmake)

# ---- pkg-config -------------------------------------------------------------------------------------------
# Libs: the module libraries (dependents first), then the dependencies' libraries as this build links
# them (MPI's C and C++ libraries included: lamina_la needs libmpi_cxx, which mpicc does not add);
# pkg-config modules (inih, hdf5-openmpi) go to Requires. Cflags: lamina's and MPI's include directories.
function(_lamina_pc_collect item out_libs out_reqs)
  set(libs ${${out_libs}})
  set(reqs ${${out_reqs}})
  if(item MATCHES "^PkgConfig::(.*)$")
    if(item STREQUAL "PkgConfig::INIH")
      list(APPEND reqs inih)
    elseif(item STREQUAL "PkgConfig::HDF5MPI")
      list(APPEND reqs hdf5-openmpi)
    endif()
  elseif(item MATCHES "^\\$<")
    # generator expressions (e.g. $<LINK_ONLY:...>): skipped
  elseif(TARGET ${item})
    get_target_property(type ${item} TYPE)
    if(NOT type STREQUAL "INTERFACE_LIBRARY")
      foreach(prop IMPORTED_LOCATION_RELEASE IMPORTED_LOCATION_NOCONFIG IMPORTED_LOCATION IMPORTED_LOCATION_RELWITHDEBINFO
                   IMPORTED_LOCATION_DEBUG)
        get_target_property(loc ${item} ${prop})
        if(loc)
          list(APPEND libs ${loc})
          break()
        endif()
      endforeach()
    endif()
    get_target_property(deps ${item} INTERFACE_LINK_LIBRARIES)
    if(deps)
      foreach(d ${deps})
        _lamina_pc_collect(${d} libs reqs)
      endforeach()
    endif()
  elseif(IS_ABSOLUTE "${item}" OR item MATCHES "^-")
    list(APPEND libs ${item})
  elseif(item)
    list(APPEND libs -l${item})
  endif()
  set(${out_libs} ${libs} PARENT_SCOPE)
  set(${out_reqs} ${reqs} PARENT_SCOPE)
endfunction()

set(_pc_libs "")
set(_pc_reqs "")
set(_pc_mods "")
foreach(t ${LAMINA_MODULE_LIBRARIES})
  list(APPEND _pc_mods -l${t})
  get_target_property(_deps ${t} LINK_LIBRARIES)
  foreach(d ${_deps})
    if(NOT d IN_LIST LAMINA_MODULE_LIBRARIES)
      _lamina_pc_collect(${d} _pc_libs _pc_reqs)
    endif()
  endforeach()
endforeach()
# the C++ runtime of lamina_la (a C program links with the C compiler)
foreach(l ${CMAKE_CXX_IMPLICIT_LINK_LIBRARIES})
  if(NOT l IN_LIST CMAKE_C_IMPLICIT_LINK_LIBRARIES)
    if(IS_ABSOLUTE "${l}" OR l MATCHES "^-")
      list(APPEND _pc_libs ${l})
    else()
      list(APPEND _pc_libs -l${l})
    endif()
  endif()
endforeach()
list(REMOVE_DUPLICATES _pc_libs)
list(REMOVE_DUPLICATES _pc_reqs)
string(REPLACE ";" " " LAMINA_PC_MODULE_LIBS "${_pc_mods}")
string(REPLACE ";" " " LAMINA_PC_DEP_LIBS "${_pc_libs}")
string(REPLACE ";" " " LAMINA_PC_REQUIRES "${_pc_reqs}")
set(LAMINA_PC_MPI_CFLAGS "")
foreach(d ${MPI_C_INCLUDE_DIRS})
  string(APPEND LAMINA_PC_MPI_CFLAGS " -I${d}")
endforeach()
# prefix relative to <libdir>/pkgconfig
set(LAMINA_PC_PREFIX_REL "..")
string(REPLACE "/" ";" _pc_parts "${CMAKE_INSTALL_LIBDIR}")
foreach(p ${_pc_parts})
  set(LAMINA_PC_PREFIX_REL "${LAMINA_PC_PREFIX_REL}/..")
endforeach()
configure_file(${PROJECT_SOURCE_DIR}/cmake/lamina.pc.in ${PROJECT_BINARY_DIR}/lamina.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/lamina.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
