#!/usr/bin/python3
"""A short coarse run that becomes periodic (docs/running.md "Periodic state", solver/cycles.h).

usage: check_periodic.py LAMINA WORK_DIR

The case: a 2 cm tube of radius 0.3 cm (coarse), viscous fluid (viscosity 1 P, so the flow's slowest mode decays
by ~e^-0.9 per cycle), a tethered and damped wall, a periodic sin^2 inlet pressure of period 0.04 s (20 steps),
time.cycles = 10, time.periodicity = 0.01, 1 rank, direct solver. Asserted:
  - cycles.csv has one row per completed cycle; the first has no change (-1); the changes fall from cycle to cycle;
  - the run ends at the first cycle whose change is <= 0.01 (periodic = 1 there and only there), before cycle 10;
    steps.csv ends at that cycle's last step; run.json has cycles.completed and cycles.periodic = 1;
  - a restart from the checkpoint of step 50 (inside cycle 3) of a copy of the output writes the same cycles.csv
    (bit for bit: same text) and steps.csv ends at the same step.
"""
import csv
import json
import math
import os
import shutil
import subprocess
import sys

LAMINA, WORK = sys.argv[1], os.path.abspath(sys.argv[2])
STEPS, TOL = 20, 0.01
CASE = """[mesh]
n_circ = 8
n_axial = 2
n_radial_lumen = 1
n_radial_layer = 1
radius = 0.3
length = 2
[fluid]
viscosity = 1
[wall]
robin_stiffness = 1e6
robin_damping = 1e4
[time]
dt = 2e-3
cycles = 10
periodicity = %g
[inlet]
type = csv
file = w.csv
periodic = true
[output]
directory = out
every = 5
cycle = 0.04
[checkpoint]
every = 10
keep = 0
[probe]
angles = 0
[solver]
type = direct
""" % TOL
fails = []


def check(cond, msg):
    if not cond:
        fails.append(msg)
        print("FAIL: " + msg)


def run(d, *extra):
    r = subprocess.run([LAMINA, "run", "case.ini"] + list(extra), cwd=d, capture_output=True, text=True)
    if r.returncode != 0:
        print(r.stdout[-3000:], r.stderr[-3000:])
        sys.exit("lamina run %s in %s exited %d" % (" ".join(extra), d, r.returncode))
    return r.stderr + r.stdout


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    a = os.path.join(WORK, "a")
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(a)
    with open(os.path.join(a, "case.ini"), "w") as f:
        f.write(CASE)
    with open(os.path.join(a, "w.csv"), "w") as f:
        f.write("time,pressure\n")
        for i in range(STEPS + 1):
            t = i * 0.002
            f.write("%.6g,%.10g\n" % (t, 1000 * math.sin(math.pi * t / 0.04) ** 2))
    log = run(a)
    out = os.path.join(a, "out")
    cyc = rows(os.path.join(out, "cycles.csv"))
    n = len(cyc)
    check(n >= 3, "%d cycles run, expected at least 3" % n)
    check([int(float(r["cycle"])) for r in cyc] == list(range(1, n + 1)), "cycle numbers %s" % [r["cycle"] for r in cyc])
    ch = [float(r["change"]) for r in cyc]
    per = [int(float(r["periodic"])) for r in cyc]
    check(ch[0] == -1, "cycle 1 change %g, expected -1" % ch[0])
    check(all(ch[k + 1] < ch[k] for k in range(1, n - 1)), "changes do not fall: %s" % ch)
    check(per[-1] == 1 and sum(per) == 1, "periodic flags %s: expected 1 only at the last cycle" % per)
    check(ch[-1] <= TOL and all(c > TOL for c in ch[1:-1]), "the run must end at the first change <= %g: %s" % (TOL, ch))
    check(n < 10, "ended at cycle %d: expected before time.cycles = 10" % n)
    last = int(rows(os.path.join(out, "steps.csv"))[-1]["step"])
    check(last == n * STEPS, "steps.csv ends at step %d, expected %d" % (last, n * STEPS))
    with open(os.path.join(out, "run.json")) as f:
        rj = json.load(f)
    check(rj.get("cycles", {}).get("completed") == n and rj.get("cycles", {}).get("periodic") == 1,
          "run.json cycles = %s" % rj.get("cycles"))
    check("periodic, the run ends here" in log, "the log does not say the run ends at the periodic state")
    print("periodic run: %d cycles, changes %s" % (n, ["%.3g" % c for c in ch]))
    # restart inside cycle 3 from a copy of the output
    b = os.path.join(WORK, "b")
    shutil.copytree(a, b)
    ob = os.path.join(b, "out")
    for name in os.listdir(ob):
        if name.startswith("checkpoint_") and int(name[11:19]) > 50:
            os.unlink(os.path.join(ob, name))
    run(b, "--restart", os.path.join(ob, "checkpoint_00000050.h5"))
    with open(os.path.join(out, "cycles.csv")) as f1, open(os.path.join(ob, "cycles.csv")) as f2:
        ta, tb = f1.read(), f2.read()
    check(ta == tb, "cycles.csv after a restart at step 50 differs:\n%s\nvs\n%s" % (tb, ta))
    lb = int(rows(os.path.join(ob, "steps.csv"))[-1]["step"])
    check(lb == last, "restarted run ends at step %d, the uninterrupted at %d" % (lb, last))
    print("check_periodic: %d failure(s)" % len(fails))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
