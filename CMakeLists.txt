cmake_minimum_required(VERSION 3.18)
# The version lives in include/lamina/lamina.h (LAMINA_VERSION_MAJOR/MINOR/PATCH), the public header, so
# that the headers a program includes and util_version() of the library cannot disagree.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/include/lamina/lamina.h" _lamina_version_lines
     REGEX "^#define LAMINA_VERSION_(MAJOR|MINOR|PATCH) +[0-9]+")
foreach(_part MAJOR MINOR PATCH)
  string(REGEX REPLACE ".*#define LAMINA_VERSION_${_part} +([0-9]+).*" "\\1" _lamina_v_${_part} "${_lamina_version_lines}")
endforeach()
project(lamina VERSION ${_lamina_v_MAJOR}.${_lamina_v_MINOR}.${_lamina_v_PATCH} LANGUAGES C CXX)

# One build for the whole project (docs/architecture.md "Layers and module dependencies"). C11 everywhere; the only C++ is the
# Trilinos shim in core/la. Dependencies come from Debian packages (scripts/install-deps.sh) or, on a
# cluster, from the site's installations (docs/hpc.md "Building on a cluster").
#
# Options (docs/hpc.md):
#   LAMINA_WERROR               OFF   warnings as errors (scripts/build.sh and CI pass ON)
#   LAMINA_SANITIZE             OFF   AddressSanitizer + UBSan
#   LAMINA_USE_TRILINOS_CONFIG  AUTO  AUTO | ON | OFF: find Trilinos by its TrilinosConfig.cmake (ON), by the
#                                     Debian library names libtrilinos_* (OFF), or OFF when those exist and
#                                     neither Trilinos_DIR nor Trilinos_ROOT is set (AUTO); cmake/LaminaDependencies.cmake
#   LAMINA_BUILD_TESTS          top   the ctest suite (tests/); default ON only as the top-level project
#   LAMINA_BUILD_EXAMPLES       top   examples/ against the build tree
#   LAMINA_INSTALL              top   install() rules: libraries, headers, LaminaConfig.cmake, lamina.pc
# As a sub-project (add_subdirectory(lamina)), link lamina::lamina; tests and install rules are off unless asked.
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(LAMINA_TOP_LEVEL ON)
else()
  set(LAMINA_TOP_LEVEL OFF)
endif()
if(LAMINA_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(LAMINA_WERROR "Treat warnings as errors" OFF)
option(LAMINA_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
set(LAMINA_USE_TRILINOS_CONFIG AUTO CACHE STRING
    "Find Trilinos by TrilinosConfig.cmake: AUTO (not when Debian's libtrilinos_* exist), ON, OFF")
set_property(CACHE LAMINA_USE_TRILINOS_CONFIG PROPERTY STRINGS AUTO ON OFF)
option(LAMINA_BUILD_TESTS "Build the tests (ctest)" ${LAMINA_TOP_LEVEL})
option(LAMINA_BUILD_EXAMPLES "Build examples/ against the build tree" ${LAMINA_TOP_LEVEL})
option(LAMINA_INSTALL "Generate install rules (libraries, headers, CMake package, pkg-config file)" ${LAMINA_TOP_LEVEL})

add_compile_options(-Wall -Wextra)
if(LAMINA_WERROR)
  add_compile_options(-Werror)
endif()
if(LAMINA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Dependencies: MPI, inih, parallel HDF5, METIS, SuiteSparse, Trilinos as imported targets (lamina_deps::*),
# found by the same file the installed LaminaConfig.cmake uses.
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/LaminaDependencies.cmake)
message(STATUS "lamina: Trilinos: ${LAMINA_TRILINOS_VIA}; HDF5: ${LAMINA_HDF5_VIA}")

find_library(MATH_LIBRARY m)

# LAMINA_GIT_COMMIT (every target; util_git_commit() returns it, `lamina --version` prints it): the
# commit of the source tree at configure time, 12 hex digits, "-dirty" if tracked files differ from
# HEAD, "unknown" if the source tree is not the top of a git checkout. Re-run cmake to refresh it.
set(LAMINA_GIT_COMMIT "unknown")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --show-toplevel WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  OUTPUT_VARIABLE LAMINA_GIT_TOP RESULT_VARIABLE LAMINA_GIT_RC ERROR_QUIET
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  get_filename_component(LAMINA_SOURCE_REAL ${PROJECT_SOURCE_DIR} REALPATH)
  if(LAMINA_GIT_RC EQUAL 0 AND LAMINA_GIT_TOP)
    get_filename_component(LAMINA_GIT_TOP ${LAMINA_GIT_TOP} REALPATH)
  endif()
  if(LAMINA_GIT_RC EQUAL 0 AND LAMINA_GIT_TOP STREQUAL LAMINA_SOURCE_REAL)
    execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short=12 HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                    OUTPUT_VARIABLE LAMINA_GIT_SHA RESULT_VARIABLE LAMINA_GIT_RC ERROR_QUIET
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(LAMINA_GIT_RC EQUAL 0 AND LAMINA_GIT_SHA)
      execute_process(COMMAND ${GIT_EXECUTABLE} diff --quiet HEAD -- WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                      RESULT_VARIABLE LAMINA_GIT_DIRTY ERROR_QUIET)
      set(LAMINA_GIT_COMMIT ${LAMINA_GIT_SHA})
      if(NOT LAMINA_GIT_DIRTY EQUAL 0)
        set(LAMINA_GIT_COMMIT ${LAMINA_GIT_SHA}-dirty)
      endif()
    endif()
  endif()
endif()
message(STATUS "lamina ${PROJECT_VERSION}, git ${LAMINA_GIT_COMMIT}")
add_compile_definitions(LAMINA_GIT_COMMIT="${LAMINA_GIT_COMMIT}")

# Inside the project, modules include each other as "util/util.h", "fsi/fsi.h", ... (the public headers'
# interface include directories, for programs and parent projects, are set on lamina_util: core/util).
include_directories(${PROJECT_SOURCE_DIR}/core ${PROJECT_SOURCE_DIR}/fsi ${PROJECT_SOURCE_DIR}/precond
                    ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/include/lamina)

# Each module directory declares its own library (lamina_<module>), so modules build independently.
foreach(mod util mesh fe partition dof la io)
  if(EXISTS ${PROJECT_SOURCE_DIR}/core/${mod}/CMakeLists.txt)
    add_subdirectory(core/${mod})
  endif()
endforeach()
# Layers depend one way: core <- fsi, core <- precond, (fsi, precond) <- solver <- apps (docs/architecture.md).
foreach(dir fsi precond solver apps)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# lamina::lamina: every module library, the one target programs link (cmake/LaminaTargets.cmake).
include(${PROJECT_SOURCE_DIR}/cmake/LaminaTargets.cmake)
if(LAMINA_INSTALL)
  include(${PROJECT_SOURCE_DIR}/cmake/LaminaInstall.cmake)
endif()

if(LAMINA_BUILD_EXAMPLES)
  set(LAMINA_DATA_DIR ${PROJECT_SOURCE_DIR}/data)
  add_subdirectory(examples)
endif()

if(LAMINA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
