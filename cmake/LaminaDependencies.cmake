# lamina's third-party dependencies as imported targets. Included by the top-level CMakeLists.txt (the
# build) and by the installed LaminaConfig.cmake (a program using the package), so both find the same
# libraries the same way (docs/hpc.md "Building on a cluster"):
#
#   MPI::MPI_C, MPI::MPI_CXX    FindMPI
#   lamina_deps::trilinos       Epetra, EpetraExt, AztecOO, ML, Amesos, Ifpack, Teuchos (+ Triutils, Galeri)
#   lamina_deps::hdf5           parallel HDF5, C API
#   lamina_deps::metis          METIS 5
#   lamina_deps::suitesparse    UMFPACK and CHOLMOD
#   lamina_deps::hypre          hypre (BoomerAMG)
#   PkgConfig::INIH             inih (pkg-config)
#
# and, for the sources of core/la and core/partition only, LAMINA_TRILINOS_INCLUDE_DIRS,
# LAMINA_SUITESPARSE_INCLUDE_DIRS and METIS_INCLUDE_DIR.
#
# Trilinos (LAMINA_USE_TRILINOS_CONFIG = AUTO | ON | OFF):
#   ON    find_package(Trilinos) (a site build's TrilinosConfig.cmake; Trilinos_DIR or CMAKE_PREFIX_PATH) and
#         use it if it has the packages above; otherwise fall back to the Debian libraries;
#   OFF   only the Debian-named libraries libtrilinos_<pkg> (what lamina links on Debian 12);
#   AUTO  (default) OFF when the Debian libraries are there and neither Trilinos_DIR nor Trilinos_ROOT is
#         set, ON otherwise. Debian's own TrilinosConfig.cmake includes the CMake files of every Trilinos
#         package and stops with errors unless dozens of -dev packages lamina does not need are installed,
#         which is why the default build links the libraries directly.
# HDF5: find_package(HDF5 COMPONENTS C) (HDF5_PREFER_PARALLEL) if it finds a parallel build
#   (HDF5_IS_PARALLEL), else pkg-config hdf5-openmpi (Debian).
#
# In the package (LaminaConfig.cmake sets _LAMINA_DEPS_PACKAGE), a missing dependency makes find_package(Lamina)
# fail with a message instead of stopping CMake; LaminaConfig.cmake passes the build's choices and paths as
# hints (_LAMINA_DEPS_HINT_*).

# The message is the concatenation of the arguments.
macro(_lamina_dep_missing)
  string(CONCAT _lamina_dep_msg ${ARGN})
  if(_LAMINA_DEPS_PACKAGE)
    set(Lamina_FOUND FALSE)
    set(Lamina_NOT_FOUND_MESSAGE "${_lamina_dep_msg}")
    return()
  else()
    message(FATAL_ERROR "${_lamina_dep_msg}")
  endif()
endmacro()

if(_LAMINA_DEPS_PACKAGE)
  include(CMakeFindDependencyMacro)
  find_dependency(MPI COMPONENTS C CXX)
  find_dependency(PkgConfig)
else()
  find_package(MPI REQUIRED COMPONENTS C CXX)
  find_package(PkgConfig REQUIRED)
endif()

# ---- inih ------------------------------------------------------------------------------------------
if(NOT TARGET PkgConfig::INIH)
  pkg_check_modules(INIH QUIET IMPORTED_TARGET inih)
  if(NOT INIH_FOUND)
    _lamina_dep_missing("lamina: inih not found by pkg-config (inih.pc, Debian: libinih-dev): set PKG_CONFIG_PATH")
  endif()
endif()

# ---- HDF5 (parallel) ---------------------------------------------------------------------------------
if(NOT TARGET lamina_deps::hdf5)
  set(HDF5_PREFER_PARALLEL TRUE)
  find_package(HDF5 QUIET COMPONENTS C)
  if(HDF5_FOUND AND HDF5_IS_PARALLEL)
    add_library(lamina_deps::hdf5 INTERFACE IMPORTED)
    set_target_properties(lamina_deps::hdf5 PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${HDF5_C_INCLUDE_DIRS}"
                          INTERFACE_LINK_LIBRARIES "${HDF5_C_LIBRARIES}")
    if(HDF5_C_DEFINITIONS)
      set_target_properties(lamina_deps::hdf5 PROPERTIES INTERFACE_COMPILE_OPTIONS "${HDF5_C_DEFINITIONS}")
    endif()
    set(LAMINA_HDF5_VIA "find_package(HDF5) ${HDF5_VERSION}")
    set(LAMINA_HDF5_PKGCONFIG "")
  else()
    pkg_check_modules(HDF5MPI QUIET IMPORTED_TARGET hdf5-openmpi)
    if(NOT HDF5MPI_FOUND)
      _lamina_dep_missing("lamina: no parallel HDF5: find_package(HDF5) found ${HDF5_FOUND} (parallel: "
                          "${HDF5_IS_PARALLEL}) and pkg-config has no hdf5-openmpi: set HDF5_ROOT to a parallel "
                          "HDF5 (Debian: libhdf5-openmpi-dev)")
    endif()
    add_library(lamina_deps::hdf5 INTERFACE IMPORTED)
    set_target_properties(lamina_deps::hdf5 PROPERTIES INTERFACE_LINK_LIBRARIES PkgConfig::HDF5MPI)
    set(LAMINA_HDF5_VIA "pkg-config hdf5-openmpi ${HDF5MPI_VERSION}")
    set(LAMINA_HDF5_PKGCONFIG "hdf5-openmpi")
  endif()
endif()

# ---- METIS -------------------------------------------------------------------------------------------
if(NOT TARGET lamina_deps::metis)
  find_path(METIS_INCLUDE_DIR metis.h HINTS ${_LAMINA_DEPS_HINT_METIS_INCLUDE})
  find_library(METIS_LIBRARY metis HINTS ${_LAMINA_DEPS_HINT_METIS_LIBDIR})
  if(NOT METIS_INCLUDE_DIR OR NOT METIS_LIBRARY)
    _lamina_dep_missing("lamina: METIS not found (metis.h: ${METIS_INCLUDE_DIR}, library: ${METIS_LIBRARY}): add "
                        "its prefix to CMAKE_PREFIX_PATH (Debian: libmetis-dev)")
  endif()
  add_library(lamina_deps::metis INTERFACE IMPORTED)
  set_target_properties(lamina_deps::metis PROPERTIES INTERFACE_LINK_LIBRARIES "${METIS_LIBRARY}")
endif()

# ---- hypre (BoomerAMG, the distributed S and G sub-solver precond/sub_hypre.c) ---------------------------
if(NOT TARGET lamina_deps::hypre)
  find_path(HYPRE_INCLUDE_DIR HYPRE_parcsr_ls.h PATH_SUFFIXES hypre HINTS ${_LAMINA_DEPS_HINT_HYPRE_INCLUDE})
  find_library(HYPRE_LIBRARY HYPRE HINTS ${_LAMINA_DEPS_HINT_HYPRE_LIBDIR})
  if(NOT HYPRE_INCLUDE_DIR OR NOT HYPRE_LIBRARY)
    _lamina_dep_missing("lamina: hypre not found (HYPRE_parcsr_ls.h: ${HYPRE_INCLUDE_DIR}, library: ${HYPRE_LIBRARY}): "
                        "add its prefix to CMAKE_PREFIX_PATH (Debian: libhypre-dev)")
  endif()
  add_library(lamina_deps::hypre INTERFACE IMPORTED)
  set_target_properties(lamina_deps::hypre PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${HYPRE_INCLUDE_DIR}"
                        INTERFACE_LINK_LIBRARIES "${HYPRE_LIBRARY}")
endif()

# ---- SuiteSparse: UMFPACK, CHOLMOD ---------------------------------------------------------------------
if(NOT TARGET lamina_deps::suitesparse)
  find_path(UMFPACK_INCLUDE_DIR umfpack.h PATH_SUFFIXES suitesparse HINTS ${_LAMINA_DEPS_HINT_SUITESPARSE_INCLUDE})
  find_path(CHOLMOD_INCLUDE_ROOT suitesparse/cholmod.h HINTS ${_LAMINA_DEPS_HINT_SUITESPARSE_ROOT}) # la_chol.c
  find_library(UMFPACK_LIBRARY umfpack HINTS ${_LAMINA_DEPS_HINT_SUITESPARSE_LIBDIR})
  find_library(CHOLMOD_LIBRARY cholmod HINTS ${_LAMINA_DEPS_HINT_SUITESPARSE_LIBDIR})
  if(NOT UMFPACK_INCLUDE_DIR OR NOT CHOLMOD_INCLUDE_ROOT OR NOT UMFPACK_LIBRARY OR NOT CHOLMOD_LIBRARY)
    _lamina_dep_missing("lamina: SuiteSparse not found (umfpack.h: ${UMFPACK_INCLUDE_DIR}, suitesparse/cholmod.h: "
                        "${CHOLMOD_INCLUDE_ROOT}, libumfpack: ${UMFPACK_LIBRARY}, libcholmod: ${CHOLMOD_LIBRARY}): add "
                        "its prefix to CMAKE_PREFIX_PATH (Debian: libsuitesparse-dev)")
  endif()
  set(LAMINA_SUITESPARSE_INCLUDE_DIRS ${UMFPACK_INCLUDE_DIR} ${CHOLMOD_INCLUDE_ROOT})
  list(REMOVE_DUPLICATES LAMINA_SUITESPARSE_INCLUDE_DIRS)
  add_library(lamina_deps::suitesparse INTERFACE IMPORTED)
  set_target_properties(lamina_deps::suitesparse PROPERTIES
                        INTERFACE_LINK_LIBRARIES "${UMFPACK_LIBRARY};${CHOLMOD_LIBRARY}")
endif()

# ---- Trilinos ------------------------------------------------------------------------------------------
if(NOT TARGET lamina_deps::trilinos)
  if(NOT DEFINED LAMINA_USE_TRILINOS_CONFIG)
    set(LAMINA_USE_TRILINOS_CONFIG AUTO)
  endif()
  string(TOUPPER "${LAMINA_USE_TRILINOS_CONFIG}" _lamina_tcfg)
  # the Trilinos packages lamina calls (core/la/la_trilinos.cpp) and, for the Debian libraries, the ones they
  # need at link time
  set(LAMINA_TRILINOS_PACKAGES Epetra EpetraExt AztecOO ML Amesos Ifpack Teuchos)
  set(LAMINA_TRILINOS_DEBIAN_LIBS amesos aztecoo ml ifpack galeri-epetra epetraext triutils epetra
      teuchosparameterlist teuchoscomm teuchosnumerics teuchoscore teuchosremainder)
  set(_lamina_tfound FALSE)
  if(_lamina_tcfg STREQUAL "AUTO")
    find_library(TRILINOS_epetra_LIBRARY trilinos_epetra HINTS ${_LAMINA_DEPS_HINT_TRILINOS_LIBDIR})
    if(Trilinos_DIR OR Trilinos_ROOT OR DEFINED ENV{Trilinos_DIR} OR DEFINED ENV{Trilinos_ROOT}
       OR NOT TRILINOS_epetra_LIBRARY)
      set(_lamina_tcfg ON)
    else()
      set(_lamina_tcfg OFF)
    endif()
  endif()
  if(_lamina_tcfg STREQUAL "ON" OR _lamina_tcfg STREQUAL "TRUE" OR _lamina_tcfg STREQUAL "1")
    find_package(Trilinos QUIET HINTS ${_LAMINA_DEPS_HINT_TRILINOS_DIR})
    if(Trilinos_FOUND)
      set(_lamina_tmissing "")
      foreach(pkg ${LAMINA_TRILINOS_PACKAGES})
        if(NOT pkg IN_LIST Trilinos_PACKAGE_LIST)
          list(APPEND _lamina_tmissing ${pkg})
        endif()
      endforeach()
      if(_lamina_tmissing)
        message(STATUS "lamina: Trilinos ${Trilinos_VERSION} in ${Trilinos_DIR} lacks ${_lamina_tmissing}; "
                       "trying the libtrilinos_* libraries")
      else()
        add_library(lamina_deps::trilinos INTERFACE IMPORTED)
        set_target_properties(lamina_deps::trilinos PROPERTIES
                              INTERFACE_LINK_LIBRARIES "${Trilinos_LIBRARIES};${Trilinos_TPL_LIBRARIES}")
        set(LAMINA_TRILINOS_INCLUDE_DIRS ${Trilinos_INCLUDE_DIRS} ${Trilinos_TPL_INCLUDE_DIRS})
        set(LAMINA_TRILINOS_VIA "find_package(Trilinos) ${Trilinos_VERSION} (${Trilinos_DIR})")
        set(LAMINA_TRILINOS_MODE config)
        set(_lamina_tfound TRUE)
      endif()
    endif()
  endif()
  if(NOT _lamina_tfound)
    # Debian 12: libtrilinos_<pkg>.so and the headers in <include>/trilinos
    find_path(TRILINOS_INCLUDE_DIR Epetra_MpiComm.h PATH_SUFFIXES trilinos HINTS ${_LAMINA_DEPS_HINT_TRILINOS_INCLUDE})
    set(_lamina_tlibs "")
    set(_lamina_tmissing "")
    foreach(lib ${LAMINA_TRILINOS_DEBIAN_LIBS})
      find_library(TRILINOS_${lib}_LIBRARY trilinos_${lib} HINTS ${_LAMINA_DEPS_HINT_TRILINOS_LIBDIR})
      if(TRILINOS_${lib}_LIBRARY)
        list(APPEND _lamina_tlibs ${TRILINOS_${lib}_LIBRARY})
      else()
        list(APPEND _lamina_tmissing trilinos_${lib})
      endif()
    endforeach()
    if(NOT TRILINOS_INCLUDE_DIR OR _lamina_tmissing)
      string(REPLACE ";" " " _lamina_tmissing "${_lamina_tmissing}")
      _lamina_dep_missing("lamina: Trilinos not found: no usable TrilinosConfig.cmake (LAMINA_USE_TRILINOS_CONFIG = "
                          "${LAMINA_USE_TRILINOS_CONFIG}, set Trilinos_DIR to <trilinos>/lib/cmake/Trilinos) and no "
                          "Debian libraries (missing: ${_lamina_tmissing}, Epetra_MpiComm.h: ${TRILINOS_INCLUDE_DIR})")
    endif()
    add_library(lamina_deps::trilinos INTERFACE IMPORTED)
    set_target_properties(lamina_deps::trilinos PROPERTIES INTERFACE_LINK_LIBRARIES "${_lamina_tlibs}")
    set(LAMINA_TRILINOS_INCLUDE_DIRS ${TRILINOS_INCLUDE_DIR})
    set(LAMINA_TRILINOS_VIA "libtrilinos_* (${TRILINOS_INCLUDE_DIR})")
    set(LAMINA_TRILINOS_MODE debian)
  endif()
endif()
