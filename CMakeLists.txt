cmake_minimum_required(VERSION 3.18)
project(lamina VERSION 0.1.0 LANGUAGES C CXX)

# One build for the whole project (DESIGN.md section 5). C11 everywhere; the only C++ is the
# Trilinos shim in core/la. Dependencies come from Debian packages (scripts/install-deps.sh).
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(LAMINA_WERROR "Treat warnings as errors" ON)
option(LAMINA_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

add_compile_options(-Wall -Wextra)
if(LAMINA_WERROR)
  add_compile_options(-Werror)
endif()
if(LAMINA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HDF5MPI REQUIRED IMPORTED_TARGET hdf5-openmpi)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)

find_path(METIS_INCLUDE_DIR metis.h REQUIRED)
find_library(METIS_LIBRARY metis REQUIRED)
find_path(UMFPACK_INCLUDE_DIR umfpack.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(UMFPACK_LIBRARY umfpack REQUIRED)

# Trilinos: link the trilinos_* libraries directly (Debian's TrilinosConfig.cmake pulls in
# every package's -dev; we need only these).
find_path(TRILINOS_INCLUDE_DIR Epetra_MpiComm.h PATH_SUFFIXES trilinos REQUIRED)
set(LAMINA_TRILINOS_LIBS amesos aztecoo ml ifpack galeri-epetra epetraext triutils epetra
    teuchosparameterlist teuchoscomm teuchosnumerics teuchoscore teuchosremainder)
set(TRILINOS_LIBRARIES "")
foreach(lib ${LAMINA_TRILINOS_LIBS})
  find_library(TRILINOS_${lib}_LIBRARY trilinos_${lib} REQUIRED)
  list(APPEND TRILINOS_LIBRARIES ${TRILINOS_${lib}_LIBRARY})
endforeach()

find_library(MATH_LIBRARY m)

include_directories(${CMAKE_SOURCE_DIR}/core ${CMAKE_SOURCE_DIR}/fsi ${CMAKE_SOURCE_DIR}/precond)

# Each module directory declares its own library (lamina_<module>), so modules build independently.
foreach(mod util mesh fe partition dof la io)
  if(EXISTS ${CMAKE_SOURCE_DIR}/core/${mod}/CMakeLists.txt)
    add_subdirectory(core/${mod})
  endif()
endforeach()
foreach(dir fsi precond apps)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

enable_testing()
add_subdirectory(tests)
