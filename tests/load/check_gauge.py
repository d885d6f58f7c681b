#!/usr/bin/python3
"""Gauge loading through `lamina run` (tests/load.cmake, docs/registry.md "Reference pressure"):
the same short tube run twice, absolute (inlet dp, resistance outlet with pd0, reference 0) and gauge
([fluid] reference_pressure = P0, inlet P0 + dp, outlet pd = P0 + pd0). The loads are equal, so the flow
is: steps.csv Q_<name> agree to 1e-9 of max|Q|; p_<name>, P0d_outlet and inlet_pressure are higher by P0 to
1e-9 P0; the XDMF `pressure` of the last step is higher by P0 (min, max and mean of the field, h5_stats),
the wall `displacement` the same (max |d| to 1e-9).
usage: check_gauge.py LAMINA H5_STATS DATAFILE"""
import csv
import os
import subprocess
import sys

lamina, h5stats, data = sys.argv[1:4]
fails = []
MMHG = 1333.22
P0, DP, PD0 = 80 * MMHG, 5 * MMHG, 1 * MMHG
STEPS, DT = 3, 5e-4


def expect(cond, msg):
    print(("ok    " if cond else "FAIL  ") + msg)
    if not cond:
        fails.append(msg)


def run(name, sets):
    out = "gauge_" + name
    base = ["mesh.length=0.5", "mesh.n_axial=2", "mesh.n_circ=8", "mesh.n_radial_lumen=1", "mesh.n_radial_layer=1",
            "time.dt=%g" % DT, "time.end=%g" % (STEPS * DT), "solver.type=direct", "output.directory=" + out,
            "output.log_level=warn", "boundary.inlet.waveform=constant", "boundary.inlet.ramp=0.001",
            "boundary.outlet.condition=resistance", "boundary.outlet.r=1000"]
    cmd = [lamina, "run", data] + [a for s in base + sets for a in ("-s", s)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=280)
    if p.returncode != 0:
        expect(False, "%s: exit %d %s" % (" ".join(cmd), p.returncode, (p.stdout + p.stderr)[-2000:]))
        sys.exit(1)
    with open(os.path.join(out, "steps.csv")) as f:
        rows = list(csv.DictReader(f))
    stats = {}
    for block, field in (("fluid", "pressure"), ("wall", "displacement")):
        h5 = os.path.join(out, "%s_%06d.h5" % (block, STEPS))
        q = subprocess.run([h5stats, h5, field], capture_output=True, text=True)
        expect(q.returncode == 0, "%s: %s readable (%s)" % (h5, field, q.stderr.strip()))
        stats[field] = [float(x) for x in q.stdout.split()[1:]] if q.returncode == 0 else [0, 0, 0]
    return rows[-1], stats


a_row, a_st = run("absolute", ["boundary.inlet.pressure=%r" % DP, "boundary.outlet.pd=%r" % PD0])
g_row, g_st = run("gauge", ["fluid.reference_pressure=%r" % P0, "boundary.inlet.pressure=%r" % (P0 + DP),
                            "boundary.outlet.pd=%r" % (P0 + PD0)])
qmax = max(abs(float(a_row[k])) for k in ("Q_inlet", "Q_outlet"))
expect(qmax > 0, "the absolute run has a flow (max |Q| = %.6e cm^3/s)" % qmax)
for k in ("Q_inlet", "Q_outlet"):
    d = abs(float(g_row[k]) - float(a_row[k]))
    expect(d <= 1e-9 * qmax, "%s: gauge %s, absolute %s, difference %.3e" % (k, g_row[k], a_row[k], d))
for k in ("p_inlet", "p_outlet", "P0d_outlet", "inlet_pressure"):
    d = float(g_row[k]) - float(a_row[k])
    expect(abs(d - P0) <= 1e-9 * P0, "%s: gauge - absolute = %.9f, want P0 = %.9f (error %.2e)" % (k, d, P0, d - P0))
expect(abs(float(g_row["dp"]) - float(a_row["dp"])) <= 1e-9 * P0, "dp equal: %s %s" % (g_row["dp"], a_row["dp"]))
for i, what in enumerate(("min", "max", "mean")):
    d = g_st["pressure"][i] - a_st["pressure"][i]
    expect(abs(d - P0) <= 1e-9 * P0, "XDMF pressure %s: gauge - absolute = %.9f, want %.9f" % (what, d, P0))
dmax = max(abs(a_st["displacement"][0]), abs(a_st["displacement"][1]))
dd = max(abs(g_st["displacement"][i] - a_st["displacement"][i]) for i in range(3))
expect(dmax > 1e-6 and dd <= 1e-9 * dmax,
       "XDMF wall displacement: extreme component %.6e cm, largest difference of min/max/mean %.3e" % (dmax, dd))
print("check_gauge: %s" % ("FAILED (%d)" % len(fails) if fails else "passed"))
sys.exit(1 if fails else 0)
