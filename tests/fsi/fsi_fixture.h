/* The time-stepping fixture of the fsi test programs (test_fsi.c, test_physics.c): the state and solver of
 * the problem a test steps (one problem at a time).
 *   begin(P)         creates S and SV for P;
 *   end(P)           frees SV, S and the problem P;
 *   step(P, n, nr)   expects S to be after step n - 1, then takes step n (solver_step). */
#ifndef LAMINA_TESTS_FSI_FIXTURE_H
#define LAMINA_TESTS_FSI_FIXTURE_H

#include "fsi.h"
#include "lamina_test.h"
#include "solver/solver.h"

static fsi_state S;
static solver SV;
static inline void begin(fsi_problem *P) {
  CHECK(fsi_state_create(P, &S));
  CHECK(solver_create(P, &SV));
}
static inline void end(fsi_problem *P) {
  solver_free(&SV);
  fsi_state_free(&S);
  fsi_problem_free(P);
}
static inline void step(fsi_problem *P, int n, solver_newton_result *nr) {
  EXPECT(S.step == n - 1, "step %d after step %lld", n, (long long)S.step);
  CHECK(solver_step(&SV, &S, nr));
  (void)P;
}

#endif
