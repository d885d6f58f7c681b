#!/usr/bin/python3
"""The same answer with the performance defaults (tests/perf.cmake; issue "Performance"):
  answer RANKS  data/tube.ini (refinement 1, 20 steps to 10 ms) with today's defaults and with the settings of
                the previous defaults given explicitly (ML for S and G, fixed GMRES tolerance, no extrapolation,
                no preconditioner reuse): the probe u_r at t = 2, 4, 6, 8 ms agree within 1e-4 of the peak
                |u_r| of the previous defaults, at every probe node; Newton <= 3 per step
  reuse RANKS   facsi.reuse on vs off (fixed GMRES rtol 1e-6, everything else the default): the Newton residuals of every step and
                iteration agree within 10 solver.rtol |R_0| (the GMRES tolerance), and the reuse run rebuilt the
                fluid preconditioner less often than it updated it (prec_setup_seconds ~ 0 on kept iterations)
  chord RANKS   newton.chord_last on vs off (today's defaults otherwise): the probe u_r at every output step
                agree within 1e-5 of the peak, the chord run assembled fewer Jacobians than it made Newton
                corrections, and both stay at Newton <= 3 per step
  distributed RANKS  the default on 2 ranks (auto: cholesky_schur for S and G, ML for the fluid) against the
                default on RANKS > 2 ranks (auto: hypre for every block, docs/facsi.md "auto"): the probe u_r at
                every output step within 1e-5 of the peak, Newton <= 3 per step, and run.json records the
                chosen sub-solvers (issue "Scale-out": "same answer")
  fallback RANKS  data/stented.ini on RANKS > 2: auto's hypre cannot set up the stented structure block, so S
                falls back to cholesky_schur (run.json says why) and two steps run without a retry (label long)
usage: check_answer.py LAMINA DATAFILE MODE RANKS"""
import csv
import os
import subprocess
import sys

lamina, data, mode, ranks = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
OLD = ["-s", "facsi.structure_solver=ml", "-s", "facsi.geometry_solver=ml", "-s", "solver.eisenstat_walker=false",
       "-s", "newton.extrapolate=false", "-s", "facsi.reuse=false", "-s", "facsi.structure_smoother=symmetric_gauss_seidel",
       "-s", "facsi.geometry_smoother=symmetric_gauss_seidel", "-s", "facsi.momentum_smoother=symmetric_gauss_seidel",
       "-s", "facsi.schur_smoother=symmetric_gauss_seidel"]
fails = []


def expect(cond, msg):
    if not cond:
        fails.append(msg)
        print("FAIL:", msg)


def run(outdir, extra, nranks=None):
    cmd = ["mpiexec", "--oversubscribe", "-n", str(nranks or ranks), lamina, "run", data, "-s", "output.directory=" + outdir,
           "-s", "output.log_level=warn"] + extra
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=1200)
    expect(p.returncode == 0, "%s: exit %d %s" % (" ".join(cmd), p.returncode, (p.stdout + p.stderr)[-1500:]))
    return outdir


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def probe(outdir):
    out = {}
    for r in rows(os.path.join(outdir, "probe_theta0.csv")):
        out[(round(float(r["time"]) * 1e4), round(float(r["z"]), 9))] = float(r["u_r"])
    return out


def steps_stats(outdir):
    s = rows(os.path.join(outdir, "steps.csv"))
    newton = [int(r["newton_iterations"]) for r in s]
    lin = sum(int(r["linear_iterations"]) for r in s)
    return newton, lin / max(1, sum(newton)), sum(float(r["wall_seconds"]) for r in s) / len(s)


if mode == "answer":
    a, b = run("answer_old_np%d" % ranks, OLD), run("answer_new_np%d" % ranks, [])
    if not fails:
        pa, pb = probe(a), probe(b)
        peak = max(abs(v) for v in pa.values())
        worst = 0.0
        for t in (20, 40, 60, 80):  # 2, 4, 6, 8 ms in units of 1e-4 s
            keys = [k for k in pa if k[0] == t]
            expect(len(keys) > 5, "no probe rows at t = %g ms" % (t / 10))
            for k in keys:
                expect(k in pb, "probe row t = %g ms, z = %g missing in the new run" % (t / 10, k[1]))
                if k in pb:
                    worst = max(worst, abs(pa[k] - pb[k]))
        na, ga, sa = steps_stats(a)
        nb, gb, sb = steps_stats(b)
        print("peak |u_r| %.6e; largest probe difference at 2/4/6/8 ms %.3e = %.2e of the peak" % (peak, worst, worst / peak))
        print("previous defaults: Newton/step %.2f, GMRES/Newton %.1f, %.3f s/step; new: %.2f, %.1f, %.3f s/step"
              % (sum(na) / len(na), ga, sa, sum(nb) / len(nb), gb, sb))
        expect(worst <= 1e-4 * peak, "probe differs by %.3e > 1e-4 x peak %.3e" % (worst, peak))
        expect(max(nb) <= 3, "new defaults: up to %d Newton iterations per step" % max(nb))
elif mode == "reuse":
    fixed = ["-s", "solver.eisenstat_walker=false", "-s", "solver.rtol=1e-6"]  # a fixed GMRES tolerance to compare at
    a = run("reuse_off_np%d" % ranks, fixed + ["-s", "facsi.reuse=false"])
    b = run("reuse_on_np%d" % ranks, fixed + ["-s", "facsi.reuse=true"])
    if not fails:
        rtol = 1e-6
        ra, rb = rows(os.path.join(a, "newton.csv")), rows(os.path.join(b, "newton.csv"))
        r0 = {}
        for r in ra:
            r0.setdefault(r["step"], float(r["residual"]))
        expect(len(ra) == len(rb), "newton.csv: %d vs %d rows (different Newton counts)" % (len(ra), len(rb)))
        worst = 0.0
        for x, y in zip(ra, rb):
            d = abs(float(x["residual"]) - float(y["residual"])) / r0[x["step"]]
            worst = max(worst, d)
        kept = sum(1 for r in rb if float(r["prec_setup_seconds"]) < 0.2 * min(float(q["prec_setup_seconds"]) for q in ra))
        print("reuse: largest Newton residual difference %.2e |R_0| (limit %.0e); %d of %d corrections kept the "
              "fluid preconditioner" % (worst, 10 * rtol, kept, len(rb)))
        expect(worst <= 10 * rtol, "Newton residuals differ by %.3e |R_0|" % worst)
        expect(kept > 0, "no correction kept the preconditioner")
elif mode == "chord":
    a = run("chord_off_np%d" % ranks, ["-s", "newton.chord_last=false"])
    b = run("chord_on_np%d" % ranks, ["-s", "newton.chord_last=true"])
    if not fails:
        pa, pb = probe(a), probe(b)
        peak = max(abs(v) for v in pa.values())
        expect(set(pa) == set(pb), "probe rows differ between the runs")
        worst = max(abs(pa[k] - pb[k]) for k in pa if k in pb)
        sa, sb = rows(os.path.join(a, "steps.csv")), rows(os.path.join(b, "steps.csv"))
        ja = sum(int(float(r["jacobians"])) for r in sa)
        jb = sum(int(float(r["jacobians"])) for r in sb)
        na = sum(int(r["newton_iterations"]) for r in sa)
        nb = sum(int(r["newton_iterations"]) for r in sb)
        print("chord: largest probe difference %.3e = %.2e of the peak %.6e; Jacobians/Newton off %d/%d, on %d/%d"
              % (worst, worst / peak, peak, ja, na, jb, nb))
        expect(worst <= 1e-5 * peak, "probe differs by %.3e > 1e-5 x peak %.3e" % (worst, peak))
        expect(ja == na, "chord off: %d Jacobians for %d corrections" % (ja, na))
        expect(jb < nb, "chord on: no chord step (%d Jacobians for %d corrections)" % (jb, nb))
        expect(max(int(r["newton_iterations"]) for r in sb) <= 3, "chord on: more than 3 Newton iterations in a step")
elif mode == "distributed":
    import json
    a = run("dist_exact_np2", [], 2)
    b = run("dist_hypre_np%d" % ranks, [])
    if not fails:
        pa, pb = probe(a), probe(b)
        peak = max(abs(v) for v in pa.values())
        expect(set(pa) == set(pb), "probe rows differ between the runs")
        worst = max(abs(pa[k] - pb[k]) for k in pa if k in pb)
        na, ga, _ = steps_stats(a)
        nb, gb, _ = steps_stats(b)
        ja, jb = (json.load(open(os.path.join(d, "run.json"))) for d in (a, b))
        sa, sb = ja.get("facsi_solvers", {}), jb.get("facsi_solvers", {})
        print("distributed: largest probe difference %.3e = %.2e of the peak %.6e; GMRES/Newton %.2f (2 ranks: %s) "
              "against %.2f (%d ranks: %s)" % (worst, worst / peak, peak, ga, sa, gb, ranks, sb))
        expect(worst <= 1e-5 * peak, "probe differs by %.3e > 1e-5 x peak %.3e" % (worst, peak))
        expect(max(na + nb) <= 3, "more than 3 Newton iterations in a step")
        expect(sa.get("structure") == "cholesky_schur" and sa.get("momentum") == "ml", "2 ranks chose %s" % sa)
        expect(all(sb.get(k) == "hypre" for k in ("structure", "geometry", "momentum", "schur")),
               "%d ranks chose %s" % (ranks, sb))
        expect("ranks" in sb.get("structure_auto", ""), "no reason recorded: %s" % sb)
elif mode == "fallback":
    import json
    # the stented case (DATAFILE = data/stented.ini) on RANKS > 2: BoomerAMG refuses its structure block, auto
    # falls back to cholesky_schur for S (docs/facsi.md "auto") and the steps run without a retry
    a = run("fallback_np%d" % ranks, ["-s", "time.end=0.002"])
    if not fails:
        sa = json.load(open(os.path.join(a, "run.json"))).get("facsi_solvers", {})
        s = rows(os.path.join(a, "steps.csv"))
        print("fallback: %s; %d steps, retries %s" % (sa, len(s), [r["retries"] for r in s]))
        expect(sa.get("structure") == "cholesky_schur" and "could not be set up" in sa.get("structure_auto", ""),
               "structure: %s" % sa)
        expect(sa.get("geometry") == "hypre", "geometry: %s" % sa)
        expect(len(s) == 2 and all(r["retries"] == "0" for r in s), "steps %s" % s)
print("check_answer %s: %s" % (mode, "passed" if not fails else "%d failures" % len(fails)))
sys.exit(1 if fails else 0)
