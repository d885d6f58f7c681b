#!/usr/bin/python3
"""Summary of a cardiac-cycle run of lamina (docs/cases.md "Whole cycles"), with h5py and numpy.

usage: scripts/cycle_summary.py RUN_DIR [RUN_DIR ...]

Per run directory (output of `lamina run`, wall.xdmf with the strain cell fields, steps.csv):
  - steps, simulated time, Newton per step, GMRES per Newton, retries, wall seconds per step (median);
  - flow: max |Q_inlet|, max |Q_outlet| and the volume balance: the time integral of -(Q_inlet + Q_outlet)
    (the net inflow, trapezoid rule over the steps) against the volume change of the fluid domain, which the
    wall motion makes (the divergence theorem on the moving domain; the difference is the discrete
    continuity error plus the rule's error);
  - the peak intramural strain over the output steps: the largest first principal strain and the largest
    maximum shear strain (cell fields principal_strain[0] and max_shear_strain of wall.xdmf), with the time,
    the region (cell field region) and the cylindrical position (z, r, theta) of the cell centroid.
Prints one block per run (markdown), exits 0."""
import csv
import math
import os
import re
import statistics
import sys

import h5py
import numpy as np


def steps(d):
    rows = list(csv.DictReader(open(os.path.join(d, "steps.csv"))))
    t = np.array([float(r["time"]) for r in rows])
    qi = np.array([float(r.get("Q_inlet", "nan")) for r in rows])
    qo = np.array([float(r.get("Q_outlet", "nan")) for r in rows])
    return rows, t, qi, qo


def xdmf_steps(path, field):
    """(time, h5 file) of every grid of an XDMF file that lists `field`."""
    txt = open(path).read()
    out = []
    for grid in re.findall(r"<Grid Name=\"[^\"]*\" GridType=\"Uniform\">(.*?)</Grid>", txt, re.S):
        tm = re.search(r'<Time Value="([^"]+)"', grid)
        f = re.search(r'Format="HDF">([^<:]+):/%s<' % field, grid)
        if tm and f:
            out.append((float(tm.group(1)), f.group(1)))
    return out


# degree-3 rule on the reference tet (Keast): barycentric points and weights (sum 1/6 = its volume)
KEAST3 = [((0.25, 0.25, 0.25, 0.25), -4.0 / 30.0)] + [
    (tuple(0.5 if k == i else 1.0 / 6.0 for k in range(4)), 9.0 / 120.0) for i in range(4)]
P2_EDGES = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]  # Tetrahedron_10 order (docs/output.md)


def p2_grad(lam):
    """d N_a / d xi_k (10 x 3) of the P2 tet at barycentric lam, xi = (L1, L2, L3)."""
    dl = np.array([[-1.0, -1.0, -1.0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    g = np.zeros((10, 3))
    for i in range(4):
        g[i] = (4 * lam[i] - 1) * dl[i]
    for e, (i, j) in enumerate(P2_EDGES):
        g[4 + e] = 4 * (lam[i] * dl[j] + lam[j] * dl[i])
    return g


def fluid_volume(d, h5name):
    """Volume of the deformed fluid domain: the integral of det of the isoparametric P2 map of every tet
    moved by mesh_displacement (det J is cubic in the reference coordinates: the degree-3 rule is exact)."""
    with h5py.File(os.path.join(d, "fluid_mesh.h5"), "r") as m:
        conn, xyz = np.array(m["connectivity"]), np.array(m["coordinates"])
    with h5py.File(os.path.join(d, h5name), "r") as h:
        x = (xyz + np.array(h["mesh_displacement"]).reshape(-1, 3))[conn]  # ntet x 10 x 3
    vol = 0.0
    for lam, w in KEAST3:
        J = np.einsum("tai,ak->tik", x, p2_grad(lam))
        vol += w * float(np.linalg.det(J).sum())
    return abs(vol)


def strain_peak(d):
    wall = os.path.join(d, "wall.xdmf")
    with h5py.File(os.path.join(d, "wall_mesh.h5"), "r") as m:
        conn, xyz = np.array(m["connectivity"]), np.array(m["coordinates"])
    cen = xyz[conn[:, :4]].mean(axis=1)
    best = {"eps1": (-1, None), "gmax": (-1, None)}
    for t, f in xdmf_steps(wall, "principal_strain"):
        with h5py.File(os.path.join(d, f), "r") as h:
            e1 = np.array(h["principal_strain"]).reshape(len(conn), -1)[:, 0]
            g = np.array(h["max_shear_strain"]).reshape(-1)
            reg = np.array(h["region"]).reshape(-1) if "region" in h else None
        for key, v in (("eps1", e1), ("gmax", g)):
            i = int(np.argmax(v))
            if v[i] > best[key][0]:
                best[key] = (float(v[i]), (t, i, None if reg is None else int(reg[i])))
    out = {}
    for key, (val, where) in best.items():
        if where is None:
            continue
        t, i, reg = where
        x, y, z = cen[i]
        out[key] = (val, t, reg, z, math.hypot(x, y), math.degrees(math.atan2(y, x)))
    return out


def main(dirs):
    for d in dirs:
        rows, t, qi, qo = steps(d)
        newton = [int(r["newton_iterations"]) for r in rows]
        lin = sum(int(r["linear_iterations"]) for r in rows)
        retries = sum(int(float(r["retries"])) for r in rows)
        wall_s = [float(r["wall_seconds"]) for r in rows]
        print("### %s\n" % d)
        print("- %d steps to t = %.4g s; Newton/step %.2f (max %d); GMRES/Newton %.1f; %d retries; median %.2f s/step, "
              "total %.0f s" % (len(rows), t[-1], sum(newton) / len(newton), max(newton), lin / max(1, sum(newton)),
                                retries, statistics.median(wall_s), sum(wall_s)))
        if not np.isnan(qi).all():
            fl = xdmf_steps(os.path.join(d, "fluid.xdmf"), "mesh_displacement")
            upto = t <= fl[-1][0] + 1e-12  # the inflow up to the last output step
            net = -(qi + qo)[upto]
            tt = np.concatenate(([0.0], t[upto]))
            nn = np.concatenate(([0.0], net))
            vin = float(np.sum(0.5 * (nn[1:] + nn[:-1]) * np.diff(tt)))
            dv = fluid_volume(d, fl[-1][1]) - fluid_volume(d, fl[0][1]) if len(fl) > 1 else float("nan")
            print("- flow: max |Q_inlet| %.4g cm^3/s, max |Q_outlet| %.4g cm^3/s; net inflow to t = %.4g s: %.4e cm^3; "
                  "volume change of the fluid domain from t = %.4g to %.4g s: %.4e cm^3 (difference %.2e cm^3)"
                  % (np.abs(qi).max(), np.abs(qo).max(), fl[-1][0], vin, fl[0][0], fl[-1][0], dv, vin - dv))
        pk = strain_peak(d)
        for key, name in (("eps1", "first principal strain"), ("gmax", "maximum shear strain")):
            if key in pk:
                v, tm, reg, z, r, th = pk[key]
                print("- peak %s %.3e at t = %.3f s, region tag %s, cell centroid z = %.3f cm, r = %.4f cm, "
                      "theta = %.0f deg" % (name, v, tm, reg, z, r, th))
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
