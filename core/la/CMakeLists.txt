# la: the C API over Trilinos (Epetra, AztecOO, ML, Amesos) and UMFPACK; the only C++ in lamina.
# la_chol.c: sparse Cholesky block solves (SuiteSparse CHOLMOD) on top of la.h (la_chol.h).
add_library(lamina_la STATIC la_trilinos.cpp la_umfpack.c la_chol.c)
# Trilinos headers are not -Wall -Wextra clean: include them as system headers.
target_include_directories(lamina_la SYSTEM PRIVATE ${LAMINA_TRILINOS_INCLUDE_DIRS} ${LAMINA_SUITESPARSE_INCLUDE_DIRS})
# lamina_deps::*: cmake/LaminaDependencies.cmake (Trilinos; UMFPACK and CHOLMOD)
target_include_directories(lamina_la PRIVATE ${METIS_INCLUDE_DIR}) # metis.h: la_chol.c (schur subdomains)
target_link_libraries(lamina_la PUBLIC lamina_util lamina_deps::trilinos lamina_deps::suitesparse lamina_deps::metis
                      MPI::MPI_CXX MPI::MPI_C ${MATH_LIBRARY})
