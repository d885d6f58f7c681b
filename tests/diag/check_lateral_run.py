#!/usr/bin/python3
"""steps.csv lateral_shift through `lamina run` (docs/output.md "steps.csv: lateral shift").

usage: check_lateral_run.py LAMINA DATA_FILE

Runs DATA_FILE (data/tube.ini: the axisymmetric inflation of a clamped tube by an inlet pulse) for 6 steps on
2 ranks and asserts: exit 0; steps.csv has the column lateral_shift right after jacobians (before the
Q_/p_ columns); its values are finite, >= 0 and below 1 % of the largest radial interface displacement
|u_r| of the probe at the last step (measured 0.5 %: 7.2e-5 cm against 1.3e-2 cm), and non-zero (the
discrete solution is not exactly axisymmetric; a column of zeros would be a broken column).
"""
import csv
import math
import os
import shutil
import subprocess
import sys

LAMINA, DATA = sys.argv[1:3]
OUT = "diag_lateral_run"
fails = []


def expect(cond, msg):
    if not cond:
        fails.append(msg)
        print("FAIL: " + msg)


shutil.rmtree(OUT, ignore_errors=True)
cmd = ["mpiexec", "--oversubscribe", "-n", "2", LAMINA, "run", DATA, "-s", "time.end=3e-3", "-s",
       "output.directory=" + OUT, "-s", "output.log_level=warn"]
p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=500)
expect(p.returncode == 0, "exit %d: %s" % (p.returncode, p.stdout[-1500:]))
if p.returncode == 0:
    with open(os.path.join(OUT, "steps.csv")) as f:
        rd = csv.DictReader(f)
        cols, rows = rd.fieldnames, list(rd)
    expect("lateral_shift" in cols and cols.index("lateral_shift") == cols.index("jacobians") + 1,
           "steps.csv columns %s" % cols)
    shift = [float(r["lateral_shift"]) for r in rows]
    probe = list(csv.DictReader(open(os.path.join(OUT, "probe_theta0.csv"))))
    last = max(float(r["time"]) for r in probe)
    ur = max(abs(float(r["u_r"])) for r in probe if float(r["time"]) == last)
    expect(len(shift) == 6, "%d rows, expected 6" % len(shift))
    expect(all(math.isfinite(s) and s >= 0 for s in shift), "lateral_shift %s" % shift)
    expect(max(shift) <= 0.01 * ur, "lateral_shift up to %.3g cm, above 1 %% of max |u_r| %.3g cm" % (max(shift), ur))
    expect(max(shift) > 0, "lateral_shift is 0 in every row")
    print("lateral_shift per step %s cm; max |u_r| %.4g cm (%.2f %%)" % (["%.3g" % s for s in shift], ur,
                                                                       100 * max(shift) / ur if ur else 0))
print("check_lateral_run: %s" % ("passed" if not fails else "%d failure(s)" % len(fails)))
sys.exit(1 if fails else 0)
