#!/usr/bin/python3
"""WSS of a SOLVED Poiseuille flow (tests/post.cmake, issue 9 "Tests": Poiseuille flow in a rigid tube gives
4 mu Q / (pi R^3) on Gamma within 1 % at the finest level, converging), with h5py and numpy.

usage: check_wss_solve.py LAMINA DATAFILE RANKS N_CIRC [N_CIRC ...] [--flow=Q]

For every N_CIRC (mesh.n_circ at refinement 1: P2 holds the Poiseuille profile, a quadratic in x and y,
exactly on any mesh, so the only errors are the polygonal section with N_CIRC facets and the ends)
`lamina run DATAFILE` on a short tube (radius R = 0.5, length 2) whose
wall is rigid in effect (wall.young = 1e12: |d_s| ~ 1e-13 cm), driven by a constant inlet pressure
DP = 0.1 dyne/cm^2 against outlet pressure 0 (Reynolds number ~ 3) and stepped with BDF1 and dt = 5 s to
the steady state (the slowest Stokes mode, rate ~ nu (2.405/R)^2 = 0.69/s, decays by 1/(1 + 5 x 0.69) per
step: 6e-6 after 8 steps).
Then on the interface triangles of the middle section (centroid 0.75 <= z <= 1.25, one radius away from
both ends, where the traction conditions perturb the profile) the mean of the cell field wss_magnitude
is compared with the Poiseuille value 4 mu Q / (pi R^3), Q = -Q_inlet of the last step of steps.csv.
Asserted: the relative error at the largest N_CIRC <= 1 %, the errors decrease with N_CIRC, and the
shear points along +z (the flow) on every middle triangle.

With --flow=Q the inlet is a flow-rate section instead ([boundary inlet] condition = flow_rate, flow = Q,
the default parabolic profile, fsi/profile.h): the measured -Q_inlet must equal Q to 1e-6 relative and the
WSS is compared with 4 mu Q / (pi R^3) for the PRESCRIBED Q."""
import csv
import math
import os
import re
import subprocess
import sys

import h5py
import numpy as np

FLOW = [float(a.split("=", 1)[1]) for a in sys.argv[4:] if a.startswith("--flow=")]
FLOW = FLOW[0] if FLOW else None
lamina, data, ranks = sys.argv[1], sys.argv[2], int(sys.argv[3])
levels = [int(x) for x in sys.argv[4:] if not x.startswith("--")]
MU, R, DP, STEPS, DT = 0.03, 0.5, 0.1, 8, 5.0
fails = []


def expect(cond, what):
    if not cond:
        fails.append(what)
        print("FAIL:", what)


def run(level):
    out = "wss_solve_n%d_np%d%s" % (level, ranks, "_flow" if FLOW else "")
    sets = ["mesh.radius=%g" % R, "mesh.length=2", "mesh.n_axial=4", "mesh.n_circ=%d" % level, "mesh.refinement=1",
            "fluid.viscosity=%g" % MU, "wall.young=1e12", "membrane.thickness=0", "inlet.type=pulse",
            "inlet.amplitude=%g" % DP, "inlet.duration=1e9", "outlet.pressure=0", "time.scheme=bdf1",
            "time.dt=%g" % DT, "time.end=%g" % (STEPS * DT), "output.every=%d" % STEPS, "output.wss=true",
            "output.strain=false", "output.log_level=warn", "output.directory=" + out, "mesh.memory_check=false"]
    if FLOW:
        sets += ["boundary.inlet.condition=flow_rate", "boundary.inlet.flow=%g" % FLOW]
    cmd = ["mpiexec", "--oversubscribe", "-n", str(ranks), lamina, "run", data]
    for s in sets:
        cmd += ["-s", s]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=1500)
    expect(p.returncode == 0, "n_circ %d: exit %d: %s" % (level, p.returncode, (p.stdout + p.stderr)[-1500:]))
    return out if p.returncode == 0 else None


def measure(out):
    rows = list(csv.DictReader(open(os.path.join(out, "steps.csv"))))
    q = -float(rows[-1]["Q_inlet"])
    q_out = float(rows[-1]["Q_outlet"])
    xdmf = open(os.path.join(out, "interface.xdmf")).read()
    files = re.findall(r'Format="HDF">([^<:]+):/wss_magnitude<', xdmf)
    vfiles = re.findall(r'Format="HDF">([^<:]+):/wss<', xdmf)
    with h5py.File(os.path.join(out, "interface_mesh.h5"), "r") as m:
        conn, xyz = np.array(m["connectivity"]), np.array(m["coordinates"])
    with h5py.File(os.path.join(out, files[-1]), "r") as h:
        mag = np.array(h["wss_magnitude"]).reshape(-1)
    with h5py.File(os.path.join(out, vfiles[-1]), "r") as h:
        vec = np.array(h["wss"]).reshape(-1, 3)
    zc = xyz[conn[:, :3], 2].mean(axis=1)
    mid = (zc >= 0.75) & (zc <= 1.25)
    return q, q_out, mag[mid], vec[mid]


errs = []
for lev in levels:
    out = run(lev)
    if not out:
        continue
    q, q_out, mag, vec = measure(out)
    if FLOW:
        expect(abs(q - FLOW) <= 1e-6 * FLOW, "n_circ %d: measured Q %.9e != prescribed %.9e" % (lev, q, FLOW))
        print("n_circ %d: prescribed Q %.9e, measured -Q_inlet %.9e, relative error %.3e" % (lev, FLOW, q,
                                                                                          abs(q - FLOW) / FLOW))
        q = FLOW
    exact = 4 * MU * q / (math.pi * R ** 3)
    err = abs(mag.mean() - exact) / exact
    errs.append(err)
    print("n_circ %d: Q %.6e (outlet %.6e), %d middle triangles, mean |tau_w| %.6e (min %.6e max %.6e), "
          "4 mu Q/(pi R^3) = %.6e, relative error %.3e" % (lev, q, q_out, len(mag), mag.mean(), mag.min(), mag.max(),
                                                          exact, err))
    expect(q > 0 and abs(q - q_out) <= 1e-6 * q, "n_circ %d: Q_inlet %.6e and Q_outlet %.6e differ" % (lev, -q, q_out))
    expect(len(mag) > 0 and np.all(vec[:, 2] > 0), "n_circ %d: shear not along +z on every middle triangle" % lev)
if len(errs) == len(levels) and errs:
    expect(errs[-1] <= 0.01, "largest n_circ: relative error %.3e > 1 %%" % errs[-1])
    for a, b in zip(errs, errs[1:]):
        expect(b < a, "the error does not decrease: %.3e then %.3e" % (a, b))
    if len(errs) > 1:
        print("error ratio per n_circ step: %s" % ", ".join("%.2f" % (a / b) for a, b in zip(errs, errs[1:])))
print("check_wss_solve: %s" % ("passed" if not fails else "%d failures" % len(fails)))
sys.exit(1 if fails else 0)
