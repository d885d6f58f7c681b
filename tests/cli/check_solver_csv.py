#!/usr/bin/python3
"""Check a lamina run's newton.csv / steps.csv for a solver option: DIR MODE.

MODE ew:        solver.eisenstat_walker = true: the first GMRES tolerance of every step is the
                Eisenstat-Walker start 0.1, later ones are >= solver.rtol (1e-6) and, in each step,
                at least one tolerance is looser than rtol; every step converged (steps.csv rows).
MODE continue:  solver.on_failure = continue with a GMRES cap: at least one Newton iteration hit
                the cap (gmres_residual > gmres_rtol) and the run still completed its steps."""
import csv
import sys

d, mode, nsteps = sys.argv[1], sys.argv[2], int(sys.argv[3])
rows = list(csv.DictReader(open(f"{d}/newton.csv")))
steps = list(csv.DictReader(open(f"{d}/steps.csv")))
fails = []
if len(steps) != nsteps:
    fails.append(f"{len(steps)} steps in steps.csv, expected {nsteps}")
if mode == "ew":
    for s in range(1, nsteps + 1):
        r = [x for x in rows if int(x["step"]) == s and x["gmres_rtol"] not in ("", "0")]
        tol = [float(x["gmres_rtol"]) for x in r]
        if not tol:
            fails.append(f"step {s}: no GMRES rows")
            continue
        if abs(tol[0] - 0.1) > 1e-12:
            fails.append(f"step {s}: first forcing term {tol[0]} != 0.1")
        if min(tol) < 1e-6 * (1 - 1e-12):
            fails.append(f"step {s}: forcing term {min(tol)} below solver.rtol")
    print("forcing terms:", [(x["step"], x["newton_iteration"], x["gmres_rtol"]) for x in rows])
elif mode == "continue":
    capped = [x for x in rows if x["gmres_residual"] not in ("",) and float(x["gmres_residual"]) > float(x["gmres_rtol"])]
    if not capped:
        fails.append("no GMRES solve hit the iteration cap: the test does not exercise on_failure = continue")
    print(f"{len(capped)} capped GMRES solves of {len(rows)}")
if fails:
    print("FAIL:\n  " + "\n  ".join(fails))
    sys.exit(1)
print("passed")
