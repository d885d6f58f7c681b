#!/usr/bin/python3
"""Run a shipped case file for a few steps and check what the issue asks of it (docs/cases.md):
every step present and converged, Newton iterations per step <= 4, no retry, finite flow rates and
pressure drop in steps.csv, the probe file written, run.json status "completed".

usage: check_case.py LAMINA CASE.ini STEPS RANKS OUTDIR"""
import csv
import json
import math
import os
import subprocess
import sys


def fail(msg):
    print("check_case: FAIL: " + msg)
    sys.exit(1)


def main():
    exe, ini, steps, ranks, out = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
    dt = None
    section = None
    for line in open(ini):
        s = line.split(";")[0].strip()
        if s.startswith("["):
            section = s
        elif section == "[time]" and s.startswith("dt"):
            dt = float(s.split("=")[1])
    if dt is None:
        fail("no [time] dt in " + ini)
    cmd = ["mpiexec", "-n", str(ranks), exe, "run", ini, "-s", "output.directory=" + out,
           "-s", "time.end=%.17g" % (steps * dt), "-s", "output.log_level=warn", "-s", "checkpoint.every=0"]
    print(" ".join(cmd), flush=True)
    rc = subprocess.call(cmd)
    if rc != 0:
        fail("lamina exited with %d" % rc)
    rows = list(csv.DictReader(open(os.path.join(out, "steps.csv"))))
    if [int(r["step"]) for r in rows] != list(range(1, steps + 1)):
        fail("steps.csv has steps %s, expected 1..%d" % ([r["step"] for r in rows], steps))
    for r in rows:
        n = int(r["newton_iterations"])
        if not 1 <= n <= 4:
            fail("step %s: %d Newton iterations (allowed 1..4)" % (r["step"], n))
        if int(r["retries"]) != 0:
            fail("step %s: %s retries" % (r["step"], r["retries"]))
        for k in ("Q_inlet", "Q_outlet", "dp"):
            if k not in r or not math.isfinite(float(r[k])):
                fail("step %s: column %s missing or not finite" % (r["step"], k))
        print("step %s: Newton %s, GMRES/Newton %.1f, Q_inlet %.4g cm^3/s, Q_outlet %.4g, dp %.4g dyne/cm^2"
              % (r["step"], r["newton_iterations"], float(r["gmres_per_newton"]), float(r["Q_inlet"]),
                 float(r["Q_outlet"]), float(r["dp"])))
    if not any(f.startswith("probe_theta") for f in os.listdir(out)):
        fail("no probe file in " + out)
    status = json.load(open(os.path.join(out, "run.json"))).get("status")
    if status != "completed":
        fail("run.json status %r" % status)
    print("check_case: OK")


if __name__ == "__main__":
    main()
