#!/usr/bin/python3
"""0D outlets through `lamina run` (tests/zerod.cmake; docs/formulation-fluid.md "0D outlets").

usage: check_zerod_run.py LAMINA INI RANKS
The Gmsh tube with two outlets (tests/registry/tube3.msh) with outlet_a an RCR and outlet_b a coronary outlet
(Pim(t) a sine2 pulse) and a pressure pulse at the inlet, 8 steps on RANKS ranks:
  * every step converges in <= 4 Newton iterations;
  * the 0D states written to steps.csv follow the models' own time scheme driven by the written flows Q_outlet_a,
    Q_outlet_b: BDF1 for the first step, then BDF2, integrated here from the circuits' equations (not lamina's
    matrices): rcr  C dPc/dt = Q - (Pc - Pd)/Rd;  coronary  Ca dP1/dt = Q - (P1 - P2)/Ram,
    Cim d(P2 - Pim)/dt = (P1 - P2)/Ram - (P2 - Pv)/Rv; to 1e-9 relative (the flows are written with 17 digits);
  * the written outlet pressures are P0d = Pc + Rp Q and P1 + Ra Q (1e-9);
  * the two outlets differ (the coronary's Pim drives a backflow-free but different flow): |Q_a - Q_b| > 1e-3 |Q_a|;
the fluid mesh displacement is exactly 0 on the outlet plane (the 0D sections are sections of the geometry problem);
then a run with outlet_a a resistance and outlet_b a pressure outlet: P0d_outlet_a = R Q_outlet_a + Pd (1e-12).
The steady-state and step-by-step kernels are tested alone in tests/fsi/test_zerod.c."""
import csv
import math
import os
import shutil
import subprocess
import sys

lamina, ini, ranks = sys.argv[1], sys.argv[2], int(sys.argv[3])
fails = []
RCR = dict(rp=200.0, c=2e-5, rd=2000.0, pd=50.0)
COR = dict(ra=150.0, ram=400.0, rv=600.0, ca=1e-5, cim=4e-5, pv=20.0, amp=800.0, dur=0.003, p0=300.0)
DT, STEPS = 5e-4, 8


def expect(cond, msg):
    if not cond:
        fails.append(msg)
        print("FAIL:", msg)


def settings():
    s = ["boundary.outlet_a.condition=rcr"] + ["boundary.outlet_a.%s=%r" % kv for kv in RCR.items()]
    s += ["boundary.outlet_b.condition=coronary", "boundary.outlet_b.waveform=sine2",
          "boundary.outlet_b.amplitude=%r" % COR["amp"], "boundary.outlet_b.duration=%r" % COR["dur"]]
    s += ["boundary.outlet_b.%s=%r" % (k, COR[k]) for k in ("ra", "ram", "rv", "ca", "cim", "pv", "p0")]
    s += ["inlet.amplitude=5000", "inlet.duration=0.002", "time.end=%r" % (STEPS * DT), "time.dt=%r" % DT]
    return [x for kv in s for x in ("-s", kv)]


def pim(t):
    return COR["amp"] * math.sin(math.pi * t / COR["dur"]) ** 2 if t < COR["dur"] else 0.0


def bdf(n):
    return (1.0, -1.0, 0.0) if n == 0 else (1.5, -2.0, 0.5)


def solve2(K, b):
    det = K[0][0] * K[1][1] - K[0][1] * K[1][0]
    return [(K[1][1] * b[0] - K[0][1] * b[1]) / det, (K[0][0] * b[1] - K[1][0] * b[0]) / det]


def rcr_march(Q):
    """Pc^{n+1}: C (a0 Pc + a1 Pc^n + a2 Pc^{n-1})/dt = Q - (Pc - Pd)/Rd, Pc^0 = the steady state Pd (Q = 0)."""
    p, hist, out = RCR, [RCR["pd"], RCR["pd"]], []
    for n, q in enumerate(Q):
        a = bdf(n)
        h = a[1] * hist[0] + a[2] * hist[1]
        pc = (q + p["pd"] / p["rd"] - p["c"] * h / DT) / (p["c"] * a[0] / DT + 1.0 / p["rd"])
        out.append(pc)
        hist = [pc, hist[0]]
    return out


def coronary_march(Q):
    """(P1, P2 - Pim)^{n+1} of the circuit with BDF, from P1 = P2 = p0 at t = 0."""
    p = COR
    x0 = [p["p0"], p["p0"] - pim(0.0)]
    hist, out = [x0, x0], []
    for n, q in enumerate(Q):
        a, t = bdf(n), (n + 1) * DT
        w = pim(t)
        # unknowns y1 = P1, y2 = P2 - Pim: Ca (a0 y1 + h1)/dt = q - (y1 - y2 - w)/Ram,
        #                                 Cim (a0 y2 + h2)/dt = (y1 - y2 - w)/Ram - (y2 + w - Pv)/Rv
        h = [a[1] * hist[0][i] + a[2] * hist[1][i] for i in range(2)]
        gm, gv = 1.0 / p["ram"], 1.0 / p["rv"]
        K = [[p["ca"] * a[0] / DT + gm, -gm], [-gm, p["cim"] * a[0] / DT + gm + gv]]
        b = [q + gm * w - p["ca"] * h[0] / DT, -gm * w - gv * (w - p["pv"]) - p["cim"] * h[1] / DT]
        y = solve2(K, b)
        out.append(y)
        hist = [y, hist[0]]
    return out


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-30)


out = "zerod_run_np%d" % ranks
shutil.rmtree(out, ignore_errors=True)
cmd = ["mpiexec", "--oversubscribe", "-n", str(ranks), lamina, "run", ini, "-s", "output.directory=" + out] + settings()
pr = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
expect(pr.returncode == 0, "exit %d: %s" % (pr.returncode, (pr.stdout + pr.stderr)[-2000:]))
rows = list(csv.DictReader(open(os.path.join(out, "steps.csv")))) if pr.returncode == 0 else []
expect(len(rows) == STEPS, "%d steps written, expected %d" % (len(rows), STEPS))
for r in rows:
    expect(int(r["newton_iterations"]) <= 4, "step %s: %s Newton iterations" % (r["step"], r["newton_iterations"]))
    expect(int(r["substeps"]) == 1, "step %s: %s sub-steps (the recurrence assumes constant dt)" % (r["step"], r["substeps"]))
if rows:
    Qa = [float(r["Q_outlet_a"]) for r in rows]
    Qb = [float(r["Q_outlet_b"]) for r in rows]
    pc, cor = rcr_march(Qa), coronary_march(Qb)
    worst = 0.0
    for n, r in enumerate(rows):
        checks = [(float(r["Pc_outlet_a"]), pc[n], "Pc_outlet_a"),
                  (float(r["P0d_outlet_a"]), pc[n] + RCR["rp"] * Qa[n], "P0d_outlet_a"),
                  (float(r["P1_outlet_b"]), cor[n][0], "P1_outlet_b"),
                  (float(r["P2mPim_outlet_b"]), cor[n][1], "P2mPim_outlet_b"),
                  (float(r["P0d_outlet_b"]), cor[n][0] + COR["ra"] * Qb[n], "P0d_outlet_b")]
        for got, want, name in checks:
            e = rel(got, want)
            worst = max(worst, e)
            expect(e <= 1e-9, "step %d: %s = %.12g, the circuit gives %.12g (%.2e relative)" % (n + 1, name, got, want, e))
    print("%d ranks: Q_a %.4g .. %.4g, Q_b %.4g .. %.4g; Pc_a %.6g .. %.6g; P1_b %.6g .. %.6g; largest relative "
          "difference to the independent BDF recurrences %.2e" % (ranks, min(Qa), max(Qa), min(Qb), max(Qb), min(pc), max(pc),
                                                                  min(c[0] for c in cor), max(c[0] for c in cor), worst))
    expect(abs(Qa[-1] - Qb[-1]) > 1e-3 * abs(Qa[-1]), "the outlets' flows agree: %g vs %g" % (Qa[-1], Qb[-1]))
# the fluid mesh does not move on the 0D sections (identity rows of the geometry problem there, as on every fluid
# section): the mesh displacement of the last step is exactly 0 on the outlet plane z = z_max, and non-zero inside
if rows:
    import glob
    import h5py
    import numpy as np
    xyz = h5py.File(os.path.join(out, "fluid_mesh.h5"), "r")["coordinates"][()]
    last = sorted(glob.glob(os.path.join(out, "fluid_0*.h5")))[-1]
    d = h5py.File(last, "r")["mesh_displacement"][()]
    plane = np.abs(xyz[:, 2] - xyz[:, 2].max()) < 1e-9
    dmax_plane, dmax_all = float(np.abs(d[plane]).max()), float(np.abs(d).max())
    print("mesh displacement (%s): max %.3e over the fluid, %.3e on the outlet plane (%d nodes)" %
          (os.path.basename(last), dmax_all, dmax_plane, int(plane.sum())))
    expect(plane.sum() > 0 and dmax_plane == 0.0 and dmax_all > 0.0,
           "mesh displacement on the 0D outlet sections %.3e (want 0; %.3e elsewhere)" % (dmax_plane, dmax_all))

# a resistance outlet_a (with a pressure outlet_b): P0d = R Q + Pd of the written flow, to 1e-12
out2 = "zerod_run_resistance_np%d" % ranks
shutil.rmtree(out2, ignore_errors=True)
R, PD = 3000.0, 40.0
cmd = ["mpiexec", "--oversubscribe", "-n", str(ranks), lamina, "run", ini, "-s", "output.directory=" + out2,
       "-s", "boundary.outlet_a.condition=resistance", "-s", "boundary.outlet_a.r=%r" % R, "-s",
       "boundary.outlet_a.pd=%r" % PD, "-s", "boundary.outlet_b.pressure=100", "-s", "time.end=%r" % (4 * DT)]
pr = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
expect(pr.returncode == 0, "resistance run: exit %d: %s" % (pr.returncode, (pr.stdout + pr.stderr)[-2000:]))
rows2 = list(csv.DictReader(open(os.path.join(out2, "steps.csv")))) if pr.returncode == 0 else []
expect(len(rows2) == 4 and "P0d_outlet_b" not in (rows2[0] if rows2 else {}), "resistance run: %d rows" % len(rows2))
worst = 0.0
for r in rows2:
    got, want = float(r["P0d_outlet_a"]), R * float(r["Q_outlet_a"]) + PD
    worst = max(worst, rel(got, want))
    expect(rel(got, want) <= 1e-12, "step %s: P0d_outlet_a %.15g, R Q + Pd %.15g" % (r["step"], got, want))
print("resistance outlet: largest relative difference of P0d to R Q + Pd %.2e over %d steps" % (worst, len(rows2)))
print("check_zerod_run: %s" % ("FAILED (%d)" % len(fails) if fails else "passed"))
sys.exit(1 if fails else 0)
