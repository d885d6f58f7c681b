#!/usr/bin/python3
"""Checkpoint/restart and signal tests of `lamina run` (tests/restart.cmake; docs/checkpoint-format.md).

usage: check_restart.py LAMINA DATAFILE MODE [RANKS]
  zerod RANKS     the same with an RCR outlet: its 0D state in the checkpoint and its steps.csv columns to 1e-12
  equal RANKS     a run of 2N steps equals N steps + restart + N steps: every field of the final checkpoint
                  to 1e-12 relative, identical Newton and GMRES counts in steps.csv/newton.csv, no gap or
                  duplicate row in steps.csv, newton.csv, the probe, and the XDMF series (2N + 1 steps)
  ranks           a 2-rank checkpoint restarted on 1 rank agrees with the 2-rank run to the solver tolerance
  sigterm         SIGTERM to every rank of a 2-rank run after a few steps (what SLURM's --signal=TERM@120
                  does to the tasks of a job step; Open MPI's mpiexec does not forward SIGTERM, see
                  docs/running.md "Signals"): exit status 3, a checkpoint of the last step, the restart
                  hint; restarting from it reproduces the uninterrupted run (1e-12)
  sigusr1         the same with SIGUSR1 sent to mpiexec (which forwards it to the ranks)
  tawss RANKS     output.cycle = 2 steps, restart at step 3 (inside a cycle): TAWSS/OSI of the cycles ending at
                  steps 2, 4, 6 equal the uninterrupted run's (1e-12) and the trapezoid of the written wss fields;
                  a checkpoint with another output.cycle or without the accumulators is refused inside a cycle
  refuse          a truncated checkpoint, a checkpoint of another mesh, another time.dt: refused with their
                  message and exit status 2 on 2 ranks within 60 s
Each run uses a short tube (data/tube.ini with mesh.length = 1, n_axial = 4) and its own directory."""
import csv
import glob
import os
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

LAMINA, DATA, MODE = sys.argv[1], sys.argv[2], sys.argv[3]
RANKS = int(sys.argv[4]) if len(sys.argv) > 4 else 1
DT = 5e-4
N = 4
SMALL = ["-s", "mesh.length=1", "-s", "mesh.n_axial=4", "-s", "output.log_level=info", "-s", "output.every=1",
         "-s", "solver.rtol=1e-8"]
fails = []


def expect(cond, msg):
    if not cond:
        fails.append(msg)
        print("FAIL:", msg)
    return cond


def mpi(ranks):
    return ["mpiexec", "--oversubscribe", "-n", str(ranks)]


def run(ranks, outdir, steps, extra=(), restart=None, check=True, timeout=600):
    cmd = mpi(ranks) + [LAMINA, "run", DATA] + SMALL + ["-s", "time.end=%.10g" % (steps * DT),
                                                        "-s", "output.directory=" + outdir] + list(extra)
    if restart:
        cmd += ["--restart", restart]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if check and p.returncode != 0:
        print(p.stdout[-3000:], p.stderr[-3000:])
        expect(False, "%s: exit status %d" % (" ".join(cmd), p.returncode))
    return p


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def checkpoint(outdir, step):
    return os.path.join(outdir, "checkpoint_%08d.h5" % step)


def compare_checkpoints(a, b, rtol, what):
    """Every dataset of a and b: max |a - b| / max |a| <= rtol (per dataset; NaN rows of absent keys equal)."""
    worst = 0.0
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        names = sorted(k for k in fa.keys() if isinstance(fa[k], h5py.Dataset))
        expect(names == sorted(k for k in fb.keys() if isinstance(fb[k], h5py.Dataset)), what + ": dataset names differ")
        expect(len(names) >= 18, what + ": %d datasets, expected >= 18" % len(names))
        for k in names:
            x, y = fa[k][()], fb[k][()]
            mask = ~np.isnan(x)
            expect(np.array_equal(mask, ~np.isnan(y)), what + ": %s: different rows present" % k)
            scale = np.max(np.abs(x[mask])) if mask.any() else 0.0
            if scale == 0.0:
                expect(np.max(np.abs(y[mask]), initial=0.0) == 0.0, what + ": %s: zero vs nonzero" % k)
                continue
            rel = np.max(np.abs(x[mask] - y[mask])) / scale
            worst = max(worst, rel)
            expect(rel <= rtol, what + ": %s differs by %.3e relative (limit %.1e)" % (k, rel, rtol))
        for attr in ("step", "time"):
            expect(fa.attrs[attr] == fb.attrs[attr], what + ": attribute %s %s vs %s" % (attr, fa.attrs[attr], fb.attrs[attr]))
    print("%s: largest relative difference %.3e over the datasets" % (what, worst))
    return worst


def compare_logs(a, b, what, counts=True):
    """steps.csv/newton.csv/probe of two runs: same steps (no gap, no duplicate) and iteration counts."""
    sa, sb = rows(os.path.join(a, "steps.csv")), rows(os.path.join(b, "steps.csv"))
    steps_b = [int(r["step"]) for r in sb]
    expect(steps_b == list(range(1, len(sb) + 1)), what + ": steps.csv steps %s (gap or duplicate)" % steps_b)
    expect(len(sa) == len(sb), what + ": %d vs %d steps" % (len(sa), len(sb)))
    for ra, rb in zip(sa, sb):
        for col in ("newton_iterations", "linear_iterations"):
            if counts:
                expect(ra[col] == rb[col], what + ": step %s %s %s vs %s" % (ra["step"], col, ra[col], rb[col]))
    na, nb = rows(os.path.join(a, "newton.csv")), rows(os.path.join(b, "newton.csv"))
    keys = [(r["step"], r["newton_iteration"]) for r in nb]
    expect(len(keys) == len(set(keys)), what + ": duplicate rows in newton.csv")
    expect(len(na) == len(nb), what + ": newton.csv %d vs %d rows" % (len(na), len(nb)))
    if counts:
        for ra, rb in zip(na, nb):
            expect(ra["gmres_iterations"] == rb["gmres_iterations"],
                   what + ": step %s Newton %s GMRES %s vs %s" % (ra["step"], ra["newton_iteration"],
                                                                  ra["gmres_iterations"], rb["gmres_iterations"]))
    pa, pb = rows(os.path.join(a, "probe_theta0.csv")), rows(os.path.join(b, "probe_theta0.csv"))
    times = sorted(set(float(r["time"]) for r in pb))
    expect(len(pa) == len(pb), what + ": probe %d vs %d rows" % (len(pa), len(pb)))
    expect(len(times) == len(sb), what + ": probe has %d times for %d steps" % (len(times), len(sb)))


def xdmf_steps(outdir, name):
    with open(os.path.join(outdir, name + ".xdmf")) as f:
        return f.read().count("<Time ")


# two 0D outlets are not possible on the tube (one outlet): an RCR outlet whose capacitor starts away from its steady
# state, so its state changes at every step (docs/formulation-fluid.md "0D outlets")
ZEROD = ["-s", "boundary.outlet.condition=rcr", "-s", "boundary.outlet.rp=300", "-s", "boundary.outlet.c=2e-5",
         "-s", "boundary.outlet.rd=3000", "-s", "boundary.outlet.p0=500", "-s", "boundary.outlet.pd=100"]


def test_equal(ranks, extra=(), tag="equal"):
    a, b = "restart_%s_np%d_a" % (tag, ranks), "restart_%s_np%d_b" % (tag, ranks)
    for d in (a, b):
        shutil.rmtree(d, ignore_errors=True)
    run(ranks, a, 2 * N, ["-s", "checkpoint.every=%d" % N] + list(extra))
    run(ranks, b, N, ["-s", "checkpoint.every=%d" % N] + list(extra))
    expect(os.path.exists(checkpoint(b, N)), "no checkpoint of step %d in %s" % (N, b))
    p = run(ranks, b, 2 * N, ["-s", "checkpoint.every=%d" % N] + list(extra), restart="latest")
    expect("restart from" in p.stdout + p.stderr, "the restart is not logged")
    compare_checkpoints(checkpoint(a, 2 * N), checkpoint(b, 2 * N), 1e-12, "%d ranks, 2N vs N + N" % ranks)
    compare_logs(a, b, "%d ranks" % ranks)
    for name in ("fluid", "wall", "interface"):
        expect(xdmf_steps(b, name) == 2 * N + 1, "%s.xdmf lists %d steps, expected %d" % (name, xdmf_steps(b, name), 2 * N + 1))
    with open(os.path.join(b, "run.json")) as f:
        txt = f.read()
    expect('"status": "completed"' in txt and "restart" in txt, "run.json of the restarted run: " + txt[:200])
    zcols = [c for c in rows(os.path.join(a, "steps.csv"))[0] if c.startswith("P0d_") or c.startswith("Pc_")]
    expect(bool(zcols) == bool(extra), "0D columns %s with settings %s" % (zcols, list(extra)))
    for c in zcols:  # the 0D pressure and state of every step: the restarted run's rows equal the uninterrupted run's
        va = np.array([float(r[c]) for r in rows(os.path.join(a, "steps.csv"))])
        vb = np.array([float(r[c]) for r in rows(os.path.join(b, "steps.csv"))])
        rel = np.max(np.abs(va - vb)) / np.max(np.abs(va))
        print("%s: restarted vs uninterrupted %.3e relative (range %.6g .. %.6g)" % (c, rel, va.min(), va.max()))
        expect(len(va) == len(vb) and rel <= 1e-12, "%s differs by %.3e" % (c, rel))


def test_ranks():
    a, b = "restart_ranks_a", "restart_ranks_b"
    for d in (a, b):
        shutil.rmtree(d, ignore_errors=True)
    run(2, a, 2 * N, ["-s", "checkpoint.every=%d" % N])
    run(2, b, N, ["-s", "checkpoint.every=%d" % N])
    run(1, b, 2 * N, ["-s", "checkpoint.every=%d" % N], restart=checkpoint(b, N))
    # GMRES stops at solver.rtol = 1e-8 and Newton at reltol 1e-6: the two partitions differ at that level
    compare_checkpoints(checkpoint(a, 2 * N), checkpoint(b, 2 * N), 1e-5, "2-rank checkpoint restarted on 1 rank")
    compare_logs(a, b, "2 -> 1 ranks", counts=False)


def rank_pids(parent):
    """The lamina processes started by mpiexec (children of mpiexec, or of its daemon)."""
    out = subprocess.run(["pgrep", "-f", "-P", str(parent), "lamina"], capture_output=True, text=True).stdout
    return [int(x) for x in out.split()]


def test_signal(signame):
    # the kept fluid preconditioner (facsi.reuse) is not part of a checkpoint: a run stopped at an arbitrary
    # step and restarted rebuilds it there, the uninterrupted run does not; bit equality needs reuse off
    # (with reuse on the two agree to the solver tolerance: measured 6e-8 relative)
    SMALL.extend(["-s", "facsi.reuse=false"])
    sig = getattr(signal, signame)
    ref, d = "restart_%s_ref" % signame.lower(), "restart_%s" % signame.lower()
    for x in (ref, d):
        shutil.rmtree(x, ignore_errors=True)
    total = 12
    run(2, ref, total, ["-s", "checkpoint.every=1000"])
    cmd = mpi(2) + [LAMINA, "run", DATA] + SMALL + ["-s", "time.end=%.10g" % (total * DT), "-s", "output.directory=" + d,
                                                    "-s", "checkpoint.every=1000"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    t0 = time.time()
    while time.time() - t0 < 300:
        path = os.path.join(d, "steps.csv")
        if os.path.exists(path) and len(rows(path)) >= 3:
            break
        time.sleep(0.05)
    if signame == "SIGUSR1":
        p.send_signal(sig)
    else:
        pids = rank_pids(p.pid)
        expect(len(pids) == 2, "found %d rank processes of mpiexec: %s" % (len(pids), pids))
        for pid in pids:
            os.kill(pid, sig)
    t_sig = time.time()
    out, _ = p.communicate(timeout=300)
    print(out[-2000:])
    done = len(rows(os.path.join(d, "steps.csv")))
    print("%s after %d steps; exit %d in %.1f s" % (signame, done, p.returncode, time.time() - t_sig))
    expect(p.returncode == 3, "exit status %d after %s, expected 3" % (p.returncode, signame))
    expect(done < total, "the run finished (%d steps) before the signal arrived" % done)
    expect(("stopped by %s" % signame) in out and "--restart latest" in out, "no stop message with the restart hint")
    expect(os.path.exists(checkpoint(d, done)), "no checkpoint of the last step %d" % done)
    with open(os.path.join(d, "run.json")) as f:
        expect(("stopped by signal %s" % signame) in f.read(), "run.json does not say the run was stopped by " + signame)
    run(2, d, total, ["-s", "checkpoint.every=1000"], restart="latest")
    compare_checkpoints(checkpoint(ref, total), checkpoint(d, total), 1e-12, signame + " + restart vs uninterrupted")
    compare_logs(ref, d, signame + " + restart")


def expect_refused(cmd, pattern, what):
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    secs = time.time() - t0
    text = p.stdout + p.stderr
    print("%s: exit %d in %.1f s: %s" % (what, p.returncode, secs, [l for l in text.splitlines() if "error" in l][:1]))
    expect(p.returncode == 2, "%s: exit status %d, expected 2" % (what, p.returncode))
    expect(pattern in text, "%s: message lacks '%s': %s" % (what, pattern, text[-800:]))
    expect(secs < 60, "%s: took %.1f s" % (what, secs))
    expect("Traceback" not in text and "(/" not in text, "%s: the message carries a trace" % what)


def test_refuse():
    d = "restart_refuse"
    shutil.rmtree(d, ignore_errors=True)
    run(2, d, 2, ["-s", "checkpoint.every=2"])
    good = checkpoint(d, 2)
    base = mpi(2) + [LAMINA, "run", DATA] + SMALL + ["-s", "time.end=%.10g" % (4 * DT), "-s", "output.directory=" + d]
    trunc = os.path.join(d, "truncated.h5")
    shutil.copy(good, trunc)
    with open(trunc, "r+b") as f:
        f.truncate(os.path.getsize(good) // 2)
    expect_refused(base + ["--restart", trunc], "truncated", "truncated checkpoint")
    expect_refused(base + ["-s", "mesh.n_axial=6", "--restart", good], "belongs to another mesh", "another mesh")
    expect_refused(base + ["-s", "time.dt=2.5e-4", "--restart", good], "time.dt", "another time step")
    expect_refused(base + ["--restart", os.path.join(d, "missing.h5")], "missing.h5", "missing checkpoint")
    empty = "restart_refuse_empty"
    os.makedirs(empty, exist_ok=True)
    expect_refused(mpi(2) + [LAMINA, "run", DATA] + SMALL + ["-s", "output.directory=" + empty, "--restart", "latest"],
                   "no checkpoint", "no checkpoint for latest")


def interface_step(outdir, k):
    with h5py.File(os.path.join(outdir, "interface_%06d.h5" % k), "r") as f:
        return {n: f[n][()] for n in f.keys()}


def test_tawss(ranks):
    a, b = "restart_tawss_np%d_a" % ranks, "restart_tawss_np%d_b" % ranks
    for d in (a, b):
        shutil.rmtree(d, ignore_errors=True)
    n, cyc = 3, 2
    extra = ["-s", "checkpoint.every=%d" % n, "-s", "output.cycle=%.10g" % (cyc * DT)]
    run(ranks, a, 2 * n, extra)
    run(ranks, b, n, extra)
    run(ranks, b, 2 * n, extra, restart="latest")
    compare_checkpoints(checkpoint(a, 2 * n), checkpoint(b, 2 * n), 1e-12, "TAWSS/OSI: 2N vs N + N")
    for k in range(1, 2 * n + 1):  # output.every = 1: XDMF step k is time step k
        fa, fb = interface_step(a, k), interface_step(b, k)
        if k % cyc:
            expect("tawss" not in fa and "tawss" not in fb, "step %d (not a cycle end) has tawss" % k)
            continue
        if not expect("tawss" in fa and "osi" in fa and "tawss" in fb and "osi" in fb, "step %d: no tawss/osi" % k):
            continue
        # the trapezoid of the written wss fields over the cycle's steps (independent of the accumulator)
        w = [interface_step(a, j)["wss"] for j in range(k - cyc, k + 1)]
        wt = [0.5 if j in (0, cyc) else 1.0 for j in range(cyc + 1)]
        iv = sum(c * x for c, x in zip(wt, w)) * DT
        im = sum(c * np.linalg.norm(x, axis=1) for c, x in zip(wt, w)) * DT
        tawss, osi = im / (cyc * DT), 0.5 * (1 - np.linalg.norm(iv, axis=1) / im)
        for name, ref in (("tawss", tawss), ("osi", osi)):
            scale = max(np.max(np.abs(fa["tawss"])), 1e-300)
            da = np.max(np.abs(fa[name] - fb[name])) / (scale if name == "tawss" else 1.0)
            dr = np.max(np.abs(fa[name] - ref)) / (scale if name == "tawss" else 1.0)
            print("step %d: %s in [%.4g, %.4g], restarted vs uninterrupted %.2e, vs trapezoid of wss %.2e" %
                  (k, name, np.min(fa[name]), np.max(fa[name]), da, dr))
            expect(da <= 1e-12, "step %d: %s of the restarted run differs by %.3e" % (k, name, da))
            expect(dr <= 1e-12, "step %d: %s differs from the trapezoid of the wss fields by %.3e" % (k, name, dr))
        expect(np.min(fa["tawss"]) > 0 and np.min(fa["osi"]) >= 0 and np.max(fa["osi"]) <= 0.5,
               "step %d: tawss/osi out of range" % k)
    ck = checkpoint(b, n)
    base = mpi(ranks) + [LAMINA, "run", DATA] + SMALL + ["-s", "time.end=%.10g" % (2 * n * DT), "-s",
                                                         "output.directory=" + b]
    expect_refused(base + ["-s", "output.cycle=%.10g" % (4 * DT), "--restart", ck], "was written with [output] cycle",
                   "another output.cycle inside a cycle")
    old = os.path.join(b, "no_accumulators.h5")  # a checkpoint of a run with output.cycle = 0 / an older version
    shutil.copy(ck, old)
    with h5py.File(old, "r+") as f:
        del f["post.cycle_acc"]
        for name in ("post.cycle", "post.started", "post.done_step"):
            del f.attrs[name]
    expect_refused(base + ["-s", "output.cycle=%.10g" % (cyc * DT), "--restart", old], "holds no TAWSS/OSI",
                   "a checkpoint without the accumulators inside a cycle")


{"equal": lambda: test_equal(RANKS), "zerod": lambda: test_equal(RANKS, ZEROD, "zerod"), "tawss": lambda: test_tawss(RANKS), "ranks": test_ranks, "sigterm": lambda: test_signal("SIGTERM"),
 "sigusr1": lambda: test_signal("SIGUSR1"), "refuse": test_refuse}[MODE]()
print("check_restart %s: %s" % (MODE, "FAILED (%d)" % len(fails) if fails else "passed"))
sys.exit(1 if fails else 0)
