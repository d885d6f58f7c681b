#!/usr/bin/python3
"""`lamina run` with the synthetic coronary waveforms on BOTH ends (tests/load.cmake, docs/waveforms.md):
periodic CSV on [boundary inlet] and [boundary outlet], ramp 0.05 s, a short tube, a few steps.
Asserts: exit 0; steps.csv has the columns Q_inlet, p_inlet, Q_outlet, p_outlet, dp with finite values;
inlet_pressure (the applied inlet load) = r(t) p_in(t) from the CSV (linear interpolation, the ramp
r = (1 - cos(pi t / T)) / 2) to 1e-9 relative; dp = p_inlet - p_outlet to round-off.
usage: check_load.py LAMINA DATAFILE WAVEFORM_DIR"""
import csv
import math
import os
import subprocess
import sys

lamina, data, wdir = sys.argv[1], sys.argv[2], sys.argv[3]
fails = []


def expect(cond, msg):
    if not cond:
        fails.append(msg)
        print("FAIL:", msg)


def table(path):
    rows = []
    with open(path) as f:
        for k, line in enumerate(f):
            if k == 0 or line.startswith("#") or not line.strip():
                continue
            t, p = line.split(",")
            rows.append((float(t), float(p)))
    return rows


def interp(rows, t):
    t0, t1 = rows[0][0], rows[-1][0]
    t = t0 + math.fmod(math.fmod(t - t0, t1 - t0) + (t1 - t0), t1 - t0)
    for (ta, pa), (tb, pb) in zip(rows, rows[1:]):
        if ta <= t <= tb:
            s = (t - ta) / (tb - ta)
            return (1 - s) * pa + s * pb
    return rows[-1][1]


RAMP, DT, STEPS = 0.05, 1e-3, 5
out = "load_coronary"
sets = ["mesh.length=1", "mesh.n_axial=4", "time.dt=%g" % DT, "time.end=%g" % (STEPS * DT), "output.directory=" + out,
        "output.log_level=warn", "probe.angles=0"]
for end in ("inlet", "outlet"):
    sets += ["boundary.%s.waveform=csv" % end, "boundary.%s.file=%s" % (end, os.path.join(wdir, "coronary_%s.csv" % end)),
             "boundary.%s.periodic=true" % end, "boundary.%s.ramp=%g" % (end, RAMP)]
cmd = [lamina, "run", data] + [a for s in sets for a in ("-s", s)]
p = subprocess.run(cmd, capture_output=True, text=True, timeout=280)
expect(p.returncode == 0, "%s: exit %d %s" % (" ".join(cmd), p.returncode, (p.stdout + p.stderr)[-2000:]))
if p.returncode == 0:
    with open(os.path.join(out, "steps.csv")) as f:
        rd = csv.DictReader(f)
        cols, rows = rd.fieldnames, list(rd)
    want = ["Q_inlet", "p_inlet", "Q_outlet", "p_outlet", "dp"]
    expect(cols[-5:] == want, "steps.csv ends with %s, want %s" % (cols[-5:], want))
    expect(len(rows) == STEPS, "%d rows, want %d" % (len(rows), STEPS))
    pin = table(os.path.join(wdir, "coronary_inlet.csv"))
    for r in rows:
        t = float(r["time"])
        vals = [float(r[c]) for c in want]
        expect(all(math.isfinite(v) for v in vals), "step %s: non-finite %s" % (r["step"], vals))
        ramp = 0.5 * (1 - math.cos(math.pi * t / RAMP)) if t < RAMP else 1.0
        load, ref = float(r["inlet_pressure"]), ramp * interp(pin, t)
        print("step %s t = %.4f: inlet load %.4f (expected %.4f), Q_in %+.4e Q_out %+.4e, p_in %.3f p_out %.3f dp %+.4f"
              % (r["step"], t, load, ref, vals[0], vals[2], vals[1], vals[3], vals[4]))
        expect(abs(load - ref) <= 1e-9 * ref, "step %s: inlet load %.17g, expected %.17g" % (r["step"], load, ref))
        expect(abs(vals[4] - (vals[1] - vals[3])) <= 1e-9 * max(abs(vals[1]), 1.0), "step %s: dp" % r["step"])
print("check_load coronary: %s" % ("FAILED (%d)" % len(fails) if fails else "passed"))
sys.exit(1 if fails else 0)
