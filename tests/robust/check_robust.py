#!/usr/bin/python3
"""Robust solves through `lamina run` (docs/running.md "Robust solves"): LAMINA CASE.ini MODE [GEO].

steady  a steady pressurised tube (time.dt = 1, equal inlet/outlet pressure, 8 steps, 2 ranks): the run
        completes (the old test stopped at step 6: |R|inf 2.28e-11 against a target of 1.69e-11); late
        steps end at the round-off floor, where |R_final| > newton.reltol |R_0| (the old test could not stop).
young   wall.young = 1e-10 (3 steps, 2 ranks): GMRES stops with an ill-conditioned Hessenberg matrix /
        breakdown, is restarted once, reported as a breakdown (never "raise solver.max_iterations"), the
        step is retried with a cut time step and the run completes.
retry   a forced failure (a soft wall, wall.young = 1.2e5, on the short tube without section stabilisation,
        backflow_gradient = 0; 1 rank, 12 steps): Newton
        stagnates at step 11, the step is retried with a cut time step and the run completes; retries/dt/
        substeps are counted in steps.csv, failed attempts are in newton.csv, times are exactly n time.dt;
        a restart from the checkpoint of the cut step (cut level active) reproduces the following steps.
ranks   the 120-tet tube on 8 ranks (partition.imbalance = 2, so that a rank owns no rows of a field): a clean
        run (ML's empty-rank fallback) within the ctest timeout.
keys    the retry keys (docs/running.md "Robust solves") on the forced failure of `retry` (1 rank):
        time.max_cuts = 0 stops at step 11 with the documented message (exit 1, "time.dt/1, the smallest
        allowed", 10 steps in steps.csv, the checkpoint of step 10); newton.stagnation = 0 with it runs the
        failed attempt to newton.max_iterations = 6 ("did not converge ... after 6 iterations", not "stagnates");
        solver.retry_rebuild = false completes with one retry fewer per failed step (a cut at once, no
        rebuilt preconditioner) than the default (2 at steps 11 and 12).
ale     [inlet] amplitude = 1e12 (2 ranks): the inverted ALE map stops the run (exit 1, one message) naming
        the step and time, the element (global id), its region and centroid, and the hint (load/amplitude
        or time.dt, geometry.extension = elastic).
soak    tests/robust/soak.ini (2 ranks): 300 steps (3 periods of 0.8 s) of a physiological pressure wave,
        80-120 mmHg, on a coarse tube with backflow stabilisation: every step in steps.csv at t = n dt, zero
        retries, one sub-step each, at most 4 Newton iterations per step, the inlet pressure reached its
        peak, and the energy of the third period stays within 1.5x that of the second (no growth).
gmsh    the tube of tests/mesh/cylinder.geo (gmsh -3 -format msh41) with tests/robust/cylinder.ini
        (data/tube.ini physics, length 1, no backflow key: the defaults; 2 ranks): runs every step to
        time.end = 0.01 s with no retry, no sub-step and at most 5 Newton iterations per step."""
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
    # guess the soft wall inverts the ALE map of the guess before GMRES runs; without the default section
    # regularisation (backflow_gradient = 0, as FORCED below): with it the 3 steps converge without a breakdown
    rc, log = run(2, out, ["-s", "wall.young=1e-10", "-s", "time.end=1.5e-3", "-s", "solver.eisenstat_walker=false",
                           "-s", "newton.extrapolate=false", "-s", "boundary.inlet.backflow_gradient=0", "-s",
                           "boundary.outlet.backflow_gradient=0"])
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
# the forced failure is the unstabilised soft-wall tube: with the default surface-gradient regularisation of
# the open sections (backflow_gradient = 0.01, bench/results/backflow.md) it runs its 12 steps without a retry,
# so the tests turn it off (the former default) to keep a failure to retry
FORCED = ["-s", "mesh.length=1", "-s", "mesh.n_axial=2", "-s", "wall.young=1.2e5", "-s", "checkpoint.every=1",
          "-s", "checkpoint.keep=0", "-s", "inlet.duration=0.0025",
          "-s", "boundary.inlet.backflow_gradient=0", "-s", "boundary.outlet.backflow_gradient=0"]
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


def keys():
    end = ["-s", "time.end=%g" % (NFORCED * 5e-4)]
    out = "robust_keys_cuts0"
    shutil.rmtree(out, ignore_errors=True)
    rc, log = run(1, out, FORCED + end + ["-s", "time.max_cuts=0"])
    expect(rc == 1, "time.max_cuts = 0: exit %d, expected 1 (the run's failure status)" % rc)
    m = re.search(r"lamina: error: step 11 \(t = 0.0055 s\) failed after (\d+) attempt\(s\) \(preconditioner rebuilt, "
                  r"time step down to 0.0005 s = time.dt/1, the smallest allowed\): Newton stagnates", log)
    expect(m and int(m.group(1)) == 2, "time.max_cuts = 0: no documented stop at step 11 after 2 attempts: %s" % log[-900:])
    s = rows(os.path.join(out, "steps.csv"))
    expect(len(s) == 10, "time.max_cuts = 0: %d steps in steps.csv, expected 10" % len(s))
    expect(os.path.exists(os.path.join(out, "checkpoint_%08d.h5" % 10)), "time.max_cuts = 0: no checkpoint of step 10")
    out = "robust_keys_stag0"
    shutil.rmtree(out, ignore_errors=True)
    # newton.max_iterations = 6: the failing step 11 still has a scaled residual of ~1e-3 there (with 10 it
    # may just converge at the last iteration, depending on the preconditioner reuse)
    rc, log = run(1, out, FORCED + end + ["-s", "time.max_cuts=0", "-s", "newton.stagnation=0", "-s",
                                          "newton.max_iterations=6"])
    expect(rc == 1 and re.search(r"step 11 .*Newton did not converge at t = 0.0055 s \(step 11\): .* after 6 iterations", log)
           and "stagnates" not in log, "newton.stagnation = 0: exit %d, no 'did not converge after 6 iterations': %s"
           % (rc, log[-900:]))
    out = "robust_keys_norebuild"
    shutil.rmtree(out, ignore_errors=True)
    rc, log = run(1, out, FORCED + end + ["-s", "solver.retry_rebuild=false"])
    expect(rc == 0, "solver.retry_rebuild = false: exit %d: %s" % (rc, log[-600:]))
    s = rows(os.path.join(out, "steps.csv")) if rc == 0 else []
    retried = [(r["step"], int(float(r["retries"])), int(float(r["substeps"]))) for r in s if r["retries"] != "0"]
    expect(retried == [("11", 1, 2), ("12", 1, 3)], "solver.retry_rebuild = false: retried steps %s, expected "
           "[('11', 1, 2), ('12', 1, 3)] (default: 2 retries each, the first a rebuild)" % retried)
    expect("rebuilt preconditioner" not in log, "solver.retry_rebuild = false still rebuilt the preconditioner")
    print("keys: max_cuts=0 stops at step 11; stagnation=0 runs 6 iterations; retry_rebuild=false retried %s" % retried)


def ale():
    out = "robust_ale"
    shutil.rmtree(out, ignore_errors=True)
    rc, log = run(2, out, ["-s", "mesh.length=1", "-s", "mesh.n_axial=2", "-s", "time.end=1e-3", "-s",
                           "inlet.amplitude=1e12"], timeout=300)
    expect(rc == 1, "inlet.amplitude = 1e12: exit %d, expected 1 (the run's failure status)" % rc)
    errs = [l for l in log.splitlines() if l.startswith("lamina: error:")]
    expect(len(errs) == 1, "%d error lines (expected one, from rank 0): %s" % (len(errs), log[-600:]))
    e = errs[0] if errs else ""
    m = re.search(r"step 1 \(t = 0.0005 s\) failed after \d+ attempt\(s\).*ALE map inverted \(J = -?[0-9.e+-]+ at quadrature "
                  r"point \d+\) in fluid element (\d+) \(region fluid, centroid \(([-0-9.e+]+), ([-0-9.e+]+), ([-0-9.e+]+)\) cm\) "
                  r"at t = [0-9.e+-]+ s \(dt = [0-9.e+-]+ s\)", e)
    expect(m, "the message lacks step, time, element, region or centroid: %s" % e)
    if m:
        x, y, z = (float(m.group(k)) for k in (2, 3, 4))
        expect(x * x + y * y <= 0.25 + 1e-9 and 0 <= z <= 1, "centroid (%g, %g, %g) outside the lumen" % (x, y, z))
    for hint in ("reduce the load (e.g. [inlet] amplitude) or time.dt", "geometry.extension = elastic"):
        expect(hint in e, "the message lacks the hint '%s'" % hint)
    print("ale: exit %d: %s" % (rc, e[:400]))


def soak():
    ini = sys.argv[4]
    out = "robust_soak"
    shutil.rmtree(out, ignore_errors=True)
    cmd = mpi(2) + [LAMINA, "run", ini, "-s", "output.directory=" + out]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=1500)
    expect(p.returncode == 0, "soak run failed (exit %d): %s" % (p.returncode, p.stdout[-800:]))
    s = rows(os.path.join(out, "steps.csv")) if p.returncode == 0 else []
    n, dt = 300, 0.008
    expect([int(r["step"]) for r in s] == list(range(1, n + 1)), "steps.csv has %d rows, expected steps 1..%d" % (len(s), n))
    for r in s:
        k = int(r["step"])
        expect(abs(float(r["time"]) - k * dt) <= 1e-9, "step %d at t = %s, not n dt" % (k, r["time"]))
        expect(int(float(r["retries"])) == 0 and int(float(r["substeps"])) == 1,
               "step %d: %s retries, %s sub-steps (expected 0 and 1)" % (k, r["retries"], r["substeps"]))
        expect(int(r["newton_iterations"]) <= 4, "step %d: %s Newton iterations (> 4)" % (k, r["newton_iterations"]))
    if len(s) == n:
        pin = max(float(r["inlet_pressure"]) for r in s)
        expect(abs(pin - 40 * 1333.22) <= 0.01 * 40 * 1333.22, "peak inlet pressure %g, expected 40 mmHg gauge" % pin)
        e2 = max(float(r["energy"]) for r in s[100:200])
        e3 = max(float(r["energy"]) for r in s[200:300])
        expect(0 < e3 <= 1.5 * e2, "energy peak of period 3 %.4e vs period 2 %.4e: grows" % (e3, e2))
        its = [int(r["newton_iterations"]) for r in s]
        print("soak: %d steps, Newton per step %d..%d (mean %.2f), GMRES total %d, energy peaks %.4e %.4e" %
              (n, min(its), max(its), sum(its) / n, sum(int(r["linear_iterations"]) for r in s), e2, e3))


def ranks():
    out = "robust_ranks"
    shutil.rmtree(out, ignore_errors=True)
    # partition.imbalance = 2 (the loosest allowed): with the balanced node ownership and the default 1.01 every
    # rank owns rows of every field, and the test needs a rank that owns none of one
    # ML for the fluid blocks (the default picks hypre beyond 2 ranks, docs/facsi.md "auto"): its empty-rank
    # fallback; then the default (hypre for every block), which takes ranks without rows as they are
    for label, extra in (("ml", ["-s", "facsi.momentum_solver=ml", "-s", "facsi.schur_solver=ml"]), ("auto", [])):
        shutil.rmtree(out, ignore_errors=True)
        rc, log = run(8, out, ["-s", "mesh.n_axial=1", "-s", "time.end=1e-3", "-s", "partition.imbalance=2"] + extra,
                      timeout=55)
        ok_msg = re.search(r"ranks is too many for this mesh", log)
        expect(rc == 0 or ok_msg, "%s: 8 ranks on the 120-tet tube: exit %d without the ranks message: %s" %
               (label, rc, log[-600:]))
        if rc == 0:
            expect(len(rows(os.path.join(out, "steps.csv"))) == 2, "%s: not 2 steps" % label)
            if label == "ml":
                expect("owns none of the" in log, "no rank without rows: the test does not exercise the empty-rank case")
        print("ranks (%s): exit %d" % (label, rc))


def gmsh():
    geo, ini = sys.argv[4], sys.argv[5]
    msh = "robust_cylinder.msh"
    p = subprocess.run(["gmsh", "-3", "-format", "msh41", geo, "-o", msh], stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True)
    expect(p.returncode == 0, "gmsh failed: %s" % p.stdout[-400:])
    out = "robust_gmsh"
    shutil.rmtree(out, ignore_errors=True)
    # tests/robust/cylinder.ini: data/tube.ini physics with the defaults of the open sections (the
    # surface-gradient regularisation backflow_gradient; bench/results/backflow.md: 20 steps, at most 4 Newton
    # per step); with no stabilisation at all the inflow at the inlet grew until Newton stagnated at step 10
    cmd = mpi(2) + [LAMINA, "run", ini, "-s", "output.directory=" + out, "-s", "output.every=1000", "-s",
                    "mesh.file=" + os.path.abspath(msh)]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=3000)
    rc, log = p.returncode, p.stdout
    expect(rc == 0, "the Gmsh tube did not run to time.end (exit %d): %s" % (rc, log[-800:]))
    s = rows(os.path.join(out, "steps.csv")) if rc == 0 else []
    expect([int(r["step"]) for r in s] == list(range(1, 21)), "%d steps, expected 1..20 (time.end = 0.01)" % len(s))
    for r in s:
        expect(abs(float(r["time"]) - int(r["step"]) * 5e-4) <= 1e-12, "step %s at t = %s" % (r["step"], r["time"]))
        expect(r["retries"] == "0" and r["substeps"] == "1", "step %s: %s retries, %s sub-steps (expected none)" %
               (r["step"], r["retries"], r["substeps"]))
        expect(int(r["newton_iterations"]) <= 5, "step %s: %s Newton iterations" % (r["step"], r["newton_iterations"]))
    print("gmsh: exit %d, %d steps, Newton per step %s" % (rc, len(s), [r["newton_iterations"] for r in s]))


{"steady": steady, "young": young, "retry": retry, "keys": keys, "ale": ale, "soak": soak, "ranks": ranks, "gmsh": gmsh}[MODE]()
if fails:
    print("FAIL:\n  " + "\n  ".join(fails))
    sys.exit(1)
print("passed")
