#!/usr/bin/python3
"""RCR outlet on a rigid straight tube with a constant inflow against the analytic solution (tests/zerod.cmake;
docs/formulation-fluid.md "0D outlets").

usage: check_rcr_analytic.py LAMINA DATAFILE
data/tube.ini shortened (L = 1, n_axial = 4), the wall rigid in effect (wall.young = 1e12), a flow-rate inlet
Q = 1 cm^3/s (constant from t = 0+, parabolic profile) and an RCR outlet (Rp 100, C 1e-4, Rd 1000: tau = Rd C =
0.1 s) starting from its steady state Pc = Pd = 0. The outflow equals the inflow (rigid, incompressible), so the
outlet pressure follows
    P(t) = Q (Rp + Rd) + Pd + (P0 - Pd - Q Rd) exp(-t / (Rd C)),  P0 = Pc(0) = 0.
Asserted, for T = 0.05 s and dt = T/5, T/10, T/20, T/40 (BDF1 first step, then BDF2, direct solver):
  * the outflow equals the prescribed inflow to 1e-4 relative at every step (the stiff wall still stores a little:
    measured 1.4e-7 at dt = T/5 to 7e-6 at T/40, against errors of P of 1e-4 .. 1e-2 relative);
  * the error |P0d(T) - P(T)| decreases with order >= 1.9 between the last three levels."""
import csv
import math
import os
import shutil
import subprocess
import sys

LAMINA, DATA = sys.argv[1], sys.argv[2]
Q, RP, C, RD, T = 1.0, 100.0, 1e-4, 1000.0, 0.05
fails = []


def expect(cond, msg):
    if not cond:
        fails.append(msg)
        print("FAIL:", msg)


def exact(t):
    return Q * (RP + RD) + (0.0 - Q * RD) * math.exp(-t / (RD * C))


def run(n):
    out = "rcr_analytic_%d" % n
    shutil.rmtree(out, ignore_errors=True)
    sets = ["mesh.length=1", "mesh.n_axial=4", "wall.young=1e12", "membrane.thickness=0", "solver.type=direct",
            "time.dt=%r" % (T / n), "time.end=%r" % T, "output.directory=" + out, "output.every=1000",
            "output.log_level=warn", "checkpoint.every=0", "newton.reltol=1e-10", "newton.abstol=1e-12",
            "boundary.inlet.condition=flow_rate", "boundary.inlet.flow=%r" % Q,
            "boundary.outlet.condition=rcr", "boundary.outlet.rp=%r" % RP, "boundary.outlet.c=%r" % C,
            "boundary.outlet.rd=%r" % RD]
    cmd = [LAMINA, "run", DATA] + [x for s in sets for x in ("-s", s)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    expect(p.returncode == 0, "dt = T/%d: exit %d: %s" % (n, p.returncode, (p.stdout + p.stderr)[-1500:]))
    if p.returncode:
        return None
    rows = list(csv.DictReader(open(os.path.join(out, "steps.csv"))))
    expect(len(rows) == n, "dt = T/%d: %d steps" % (n, len(rows)))
    worst = max(abs(float(r["Q_outlet"]) - Q) / Q for r in rows)
    expect(worst <= 1e-4, "dt = T/%d: outflow differs from the inflow by %.2e relative" % (n, worst))
    return float(rows[-1]["P0d_outlet"]), worst


errs = []
for n in (5, 10, 20, 40):
    r = run(n)
    if r is None:
        break
    e = abs(r[0] - exact(T))
    errs.append(e)
    print("dt = T/%-3d P0d(T) = %.10g, exact %.10g, error %.3e%s; outflow vs inflow %.1e" %
          (n, r[0], exact(T), e, (", order %.3f" % math.log2(errs[-2] / e)) if len(errs) > 1 else "", r[1]))
if len(errs) == 4:
    for k in (2, 3):
        o = math.log2(errs[k - 1] / errs[k])
        expect(o >= 1.9, "order %.3f between dt = T/%d and T/%d" % (o, 5 << (k - 1), 5 << k))
print("check_rcr_analytic: %s" % ("FAILED (%d)" % len(fails) if fails else "passed"))
sys.exit(1 if fails else 0)
