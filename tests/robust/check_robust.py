#!/usr/bin/python3
"""Robust solves through `lamina run` (docs/running.md "Robust solves"): LAMINA CASE.ini MODE [GEO].

steady  a steady pressurised tube (time.dt = 1, equal inlet/outlet pressure, 8 steps, 2 ranks): the run
        completes (the old test stopped at step 6: |R|inf 2.28e-11 against a target of 1.69e-11); late
        steps end at the round-off floor, where |R_final| > newton.reltol |R_0| (the old test could not stop).
young   wall.young = 1e-10 (3 steps, 2 ranks): GMRES stops with an ill-conditioned Hessenberg matrix /
        breakdown, is restarted once, reported as a breakdown (never "raise solver.max_iterations"), the
        step is retried with a cut time step and the run completes.
retry   a forced failure (a soft wall, wall.young = 1.2e5, on the short tube, 1 rank, 12 steps): Newton
        stagnates at step 11, the step is retried with a cut time step and the run completes; retries/dt/
        substeps are counted in steps.csv, failed attempts are in newton.csv, times are exactly n time.dt;
        a restart from the checkpoint of the cut step (cut level active) reproduces the following steps.
ranks   the 120-tet tube on 8 ranks: a clean run (ML's empty-rank fallback) within the ctest timeout.
gmsh    the tube of tests/mesh/cylinder.geo (gmsh -3 -format msh41, length 1) with data/tube.ini physics
        (2 ranks): runs to time.end, or, without a backflow stabilisation of the open sections, gets past step
        10 by retries and stops cleanly (message with location, failed attempts in newton.csv, checkpoint)."""
import csv
import os
import re
import shutil
import subprocess
import sys

LAMINA, CASE, MODE = sys.argv[1], sys.argv[2], sys.argv[3]
fails = []


def expect(cond, msg):
    if not cond:
        fails.append(msg)


def mpi(n):
    return ["mpiexec", "--oversubscribe", "-n", str(n)] if n > 1 else []


def run(n, out, extra, timeout=1500, restart=None):
    cmd = mpi(n) + [LAMINA, "run", CASE, "-s", "output.directory=" + out, "-s", "output.every=1000"] + extra
    if restart:
        cmd += ["--restart", restart]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout)
    return p.returncode, p.stdout


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def steady():
    out = "robust_steady"
    shutil.rmtree(out, ignore_errors=True)
    rc, log = run(2, out, ["-s", "time.dt=1", "-s", "time.end=8", "-s", "inlet.amplitude=1.33e4", "-s",
                           "inlet.duration=1e9", "-s", "outlet.pressure=1.33e4"])
    expect(rc == 0, "steady run failed (exit %d): %s" % (rc, log[-600:]))
    s = rows(os.path.join(out, "steps.csv")) if rc == 0 else []
    expect(len(s) == 8, "%d steps in steps.csv, expected 8" % len(s))
    late = [r for r in s if int(r["step"]) >= 5]
    for r in late:
        expect(float(r["residual_final"]) < 1e-8, "step %s: final |R|inf %s not at round-off" % (r["step"], r["residual_final"]))
    below_old = [r["step"] for r in late if float(r["residual_final"]) > 1e-6 * float(r["residual_initial"])]
    expect(below_old, "no late step stopped above newton.reltol |R_0|: the case does not exercise the floor")
    print("steady: steps %d, Newton per step %s, late steps stopped at the floor: %s" %
          (len(s), [r["newton_iterations"] for r in s], below_old))


def young():
    out = "robust_young"
    shutil.rmtree(out, ignore_errors=True)
    # the solver defaults of the issue (fixed GMRES tolerance, no extrapolated guess): with the extrapolated
    # guess the soft wall inverts the ALE map of the guess before GMRES runs
    rc, log = run(2, out, ["-s", "wall.young=1e-10", "-s", "time.end=1.5e-3", "-s", "solver.eisenstat_walker=false",
                           "-s", "newton.extrapolate=false"])
    expect(rc == 0, "young = 1e-10 run failed (exit %d): %s" % (rc, log[-800:]))
    expect(re.search(r"AztecOO stopped after \d+ iterations: (ill-conditioned Hessenberg matrix|numerical breakdown)", log),
           "no GMRES breakdown reported")
    expect("restarting once from its last iterate" in log, "GMRES was not restarted after the breakdown")
    expect(re.search(r"GMRES \(FaCSI\) broke down", log), "the breakdown is not reported as such")
    expect("raise solver.max_iterations" not in log, "a breakdown was reported as 'raise solver.max_iterations'")
    s = rows(os.path.join(out, "steps.csv")) if rc == 0 else []
    expect(len(s) == 3, "%d steps, expected 3" % len(s))
    retried = [r for r in s if int(float(r["retries"])) > 0]
    expect(retried and int(float(retried[0]["substeps"])) >= 2 and float(retried[0]["dt"]) < 5e-4,
           "no step retried with a cut time step: %s" % [(r["step"], r["retries"], r["dt"]) for r in s])
    n = rows(os.path.join(out, "newton.csv")) if rc == 0 else []
    expect(any(int(float(r["attempt"])) > 0 for r in n), "newton.csv has no rows of a retried attempt")
    print("young: retried steps %s" % [(r["step"], r["retries"], r["dt"], r["substeps"]) for r in retried])


# a soft wall (E = 1.2e5 instead of 3e6) on the short tube: Newton stagnates at step 11 (the wall balloons)
# and converges with dt/2; step 12 runs in the cut state. inlet.duration = 2.5 ms keeps the loads this case
# was tuned with: the pulse now loads its step average (docs/registry.md "Waveforms"), so the data/tube.ini
# 3 ms pulse loads steps 1-6; 2.5 ms loads exactly the former steps 1-5 (with 3 ms even dt/16 fails at step 11)
FORCED = ["-s", "mesh.length=1", "-s", "mesh.n_axial=2", "-s", "wall.young=1.2e5", "-s", "checkpoint.every=1",
          "-s", "checkpoint.keep=0", "-s", "inlet.duration=0.0025"]
NFORCED = 12


def retry():
    out = "robust_retry"
    shutil.rmtree(out, ignore_errors=True)
    end = ["-s", "time.end=%g" % (NFORCED * 5e-4)]
    rc, log = run(1, out, FORCED + end)
    expect(rc == 0, "forced-failure run did not complete (exit %d): %s" % (rc, log[-800:]))
    s = rows(os.path.join(out, "steps.csv")) if rc == 0 else []
    expect(len(s) == NFORCED, "%d steps, expected %d" % (len(s), NFORCED))
    expect(sum(int(float(r["retries"])) for r in s) >= 1, "no retry counted in steps.csv")
    expect(any(float(r["dt"]) < 5e-4 for r in s), "no step with a cut dt in steps.csv")
    expect(any(int(float(r["substeps"])) > 1 for r in s), "no step with sub-steps")
    for r in s:
        expect(float(r["time"]) == int(r["step"]) * 5e-4, "step %s at t = %s, not n dt" % (r["step"], r["time"]))
    n = rows(os.path.join(out, "newton.csv")) if rc == 0 else []
    failed = [r for r in n if int(float(r["attempt"])) == 0 and float(r["gmres_iterations"]) == 0]
    expect(failed, "newton.csv has no row of a failed attempt's last residual")
    expect(any(int(float(r["attempt"])) > 0 for r in n), "newton.csv has no retried attempt")
    expect("retrying with half the time step" in log, "no retry with a cut time step logged")
    cut = [int(r["step"]) for r in s if int(float(r["substeps"])) > 1]
    # restart from the checkpoint of the first cut step (the cut level is active there) reproduces the rest
    b = out + "_restart"
    shutil.rmtree(b, ignore_errors=True)
    if rc == 0 and cut and cut[0] < NFORCED:
        k = cut[0]
        shutil.copytree(out, b)
        rc2, log2 = run(1, b, FORCED + end, restart=os.path.join(b, "checkpoint_%08d.h5" % k))
        expect(rc2 == 0, "restart failed (exit %d): %s" % (rc2, log2[-600:]))
        sb = rows(os.path.join(b, "steps.csv")) if rc2 == 0 else []
        expect([r["step"] for r in sb] == [r["step"] for r in s], "restarted steps.csv steps %s" % [r["step"] for r in sb])
        for ra, rb in zip(s[k:], sb[k:]):
            for col in ("newton_iterations", "linear_iterations", "retries", "dt", "substeps"):
                expect(ra[col] == rb[col], "step %s %s: %s (2N) vs %s (N + restart + N)" % (ra["step"], col, ra[col], rb[col]))
            for col in ("residual_final", "energy"):
                x, y = float(ra[col]), float(rb[col])
                expect(abs(x - y) <= 1e-10 * max(abs(x), 1e-300), "step %s %s: %r vs %r" % (ra["step"], col, x, y))
        print("retry: restart from step %d reproduces steps %s" % (k, [r["step"] for r in sb[k:]]))
    else:
        expect(False, "no cut step before the last step: the restart in a cut state is not exercised (cut %s)" % cut)
    print("retry: %s" % [(r["step"], r["newton_iterations"], r["retries"], r["dt"], r["substeps"]) for r in s
                         if r["retries"] != "0" or r["substeps"] != "1"])


def ranks():
    out = "robust_ranks"
    shutil.rmtree(out, ignore_errors=True)
    rc, log = run(8, out, ["-s", "mesh.n_axial=1", "-s", "time.end=1e-3"], timeout=55)
    ok_msg = re.search(r"ranks is too many for this mesh", log)
    expect(rc == 0 or ok_msg, "8 ranks on the 120-tet tube: exit %d without the ranks message: %s" % (rc, log[-600:]))
    if rc == 0:
        expect(len(rows(os.path.join(out, "steps.csv"))) == 2, "not 2 steps")
        expect("owns none of the" in log, "no rank without rows: the test does not exercise the empty-rank case")
    print("ranks: exit %d" % rc)


def gmsh():
    geo = sys.argv[4]
    msh = "robust_cylinder.msh"
    p = subprocess.run(["gmsh", "-3", "-format", "msh41", geo, "-o", msh], stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True)
    expect(p.returncode == 0, "gmsh failed: %s" % p.stdout[-400:])
    out = "robust_gmsh"
    shutil.rmtree(out, ignore_errors=True)
    rc, log = run(2, out, ["-s", "mesh.type=gmsh", "-s", "mesh.file=" + os.path.abspath(msh), "-s", "mesh.length=1"],
                  timeout=3000)
    s = rows(os.path.join(out, "steps.csv"))
    n = rows(os.path.join(out, "newton.csv"))
    if rc == 0:
        expect(len(s) == 20 and float(s[-1]["time"]) == 20 * 5e-4, "%d steps, expected 20 (time.end = 0.01)" % len(s))
    else:
        # Without a backflow stabilisation of the open sections (fsi/assemble.c, docs/running.md "Robust
        # solves") the inflow at the inlet becomes unstable after t = 5.5 ms: the run must get past the step
        # that used to stop it (step 10, now retried with dt/2) and stop cleanly: message with step, time,
        # field and coordinates, the failed attempts in newton.csv, the checkpoint of the last good step.
        expect(len(s) >= 11, "stopped after %d steps: the retries did not get past step 10" % len(s))
        m = re.search(r"lamina: error: step (\d+) \(t = [0-9.e+-]+ s\) failed after \d+ attempt.*at \(", log)
        expect(m, "no clean failure message with the step, time and location: %s" % log[-800:])
        last = len(s)
        expect(os.path.exists(os.path.join(out, "checkpoint_%08d.h5" % last)), "no checkpoint of the last good step %d" % last)
        failed = [r for r in n if int(r["step"]) == last + 1]
        expect(len(failed) >= 4 and any(int(float(r["attempt"])) > 0 for r in failed),
               "newton.csv does not record the failed attempts of step %d (%d rows)" % (last + 1, len(failed)))
    expect(any(int(float(r["retries"])) > 0 for r in s), "no retried step: the case no longer exercises the retries")
    print("gmsh: exit %d, %d steps, retried %s" % (rc, len(s), [(r["step"], r["retries"], r["substeps"]) for r in s
                                                         if r["retries"] != "0"]))


{"steady": steady, "young": young, "retry": retry, "ranks": ranks, "gmsh": gmsh}[MODE]()
if fails:
    print("FAIL:\n  " + "\n  ".join(fails))
    sys.exit(1)
print("passed")
