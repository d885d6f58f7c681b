#!/usr/bin/python3
"""Pressure buckling of the untethered stenosed tube (docs/cases.md "Pressure buckling", issue 20 item 3).

usage: buckling.py LAMINA OUTDIR GAUGE_MMHG [GAUGE_MMHG ...] [--ranks N] [--end T]

For each gauge pressure P (mmHg above the reference pressure, both sections alike: no flow is driven), runs
data/stenosis_case4.ini (paper geometry and materials, clamped ends, traction-free outer wall) with constant
section pressures p_ref + P after its 0.05 s ramp to t = --end (default 0.15 s), and reads steps.csv's
`lateral_shift` (the largest mean lateral displacement of an axial section of the interface, docs/output.md). The
growth factor per 10 ms compares the largest lateral_shift in the two halves of [0.03 s, end] (after most of the
ramp; the lateral motion oscillates, so peak amplitudes are compared); > 1 means a growing lateral (buckling)
mode. --no-run reads the steps.csv files of an earlier invocation. Prints a Markdown table row per
pressure: P, growth per 10 ms, lateral_shift at the end, Newton iterations per step, the run's exit status
(--no-run: 0).
"""
import csv
import math
import os
import re
import subprocess
import sys

MMHG = 1333.22


def args():
    a = sys.argv[1:]
    ranks, end = 1, 0.15
    if "--ranks" in a:
        i = a.index("--ranks"); ranks = int(a[i + 1]); del a[i:i + 2]
    if "--end" in a:
        i = a.index("--end"); end = float(a[i + 1]); del a[i:i + 2]
    run = "--no-run" not in a
    a = [x for x in a if x != "--no-run"]
    return a[0], a[1], [float(x) for x in a[2:]], ranks, end, run


def case_text(src, p_abs):
    """data/stenosis_case4.ini with both sections at the constant pressure p_abs (dyne/cm^2)."""
    text = open(src).read()
    out, skip = [], False
    for line in text.splitlines():
        if re.match(r"\[boundary (inlet|outlet)\]", line):
            name = line.strip()[10:-1]
            out += [line, "condition = normal_stress", "waveform = constant", "pressure = %.6g" % p_abs,
                    "ramp = 0.05"] + (["backflow = 1"] if name == "outlet" else [])
            skip = True
            continue
        if skip and line.startswith("["):
            skip = False
        if not skip:
            out.append(line)
    return "\n".join(out) + "\n"


def growth(rows, t0):
    """Amplitude growth of lateral_shift per 10 ms: the largest value in the second half of [t0, end] over the
    largest in the first half, to the power 10 ms / (half length) (the lateral motion oscillates: a ratio of peak
    amplitudes, not a log-slope)."""
    pts = [(float(r["time"]), float(r["lateral_shift"])) for r in rows if float(r["time"]) >= t0]
    if len(pts) < 10:
        return float("nan")
    tm = 0.5 * (pts[0][0] + pts[-1][0])
    a1 = max(v for t, v in pts if t < tm)
    a2 = max(v for t, v in pts if t >= tm)
    return (a2 / a1) ** (0.01 / (pts[-1][0] - tm)) if a1 > 0 else float("inf")


def main():
    lamina, outdir, gauges, ranks, end, run = args()
    src = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "stenosis_case4.ini")
    ref = float(re.search(r"reference_pressure = ([0-9.e+]+)", open(src).read()).group(1))
    os.makedirs(outdir, exist_ok=True)
    print("| gauge P [mmHg] | growth of the lateral_shift amplitude per 10 ms (t >= 0.03 s) | lateral_shift at the end [cm] | "
          "Newton per step | exit |")
    print("|---|---|---|---|---|")
    for g in gauges:
        d = os.path.join(outdir, "p%g" % g)
        os.makedirs(d, exist_ok=True)
        ini = os.path.join(d, "case.ini")
        with open(ini, "w") as f:
            f.write(case_text(src, ref + g * MMHG))
        cmd = (["mpiexec", "-n", str(ranks)] if ranks > 1 else []) + [
            lamina, "run", ini, "-s", "output.directory=" + os.path.join(d, "out"), "-s", "time.end=%g" % end,
            "-s", "time.cycles=0", "-s", "output.every=1000", "-s", "checkpoint.every=0", "-s", "time.max_cuts=2",
            "--force"]
        rc = 0
        if run:
            with open(os.path.join(d, "log.txt"), "w") as log:
                rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT)
        try:
            rows = list(csv.DictReader(open(os.path.join(d, "out", "steps.csv"))))
        except OSError:
            rows = []
        gr = growth(rows, 0.03)
        last = float(rows[-1]["lateral_shift"]) if rows else float("nan")
        nn = sum(float(r["newton_iterations"]) for r in rows) / len(rows) if rows else float("nan")
        print("| %g | %.3g | %.3e (t = %.3g s) | %.2f | %d |" % (g, gr, last, float(rows[-1]["time"]) if rows else float("nan"), nn, rc),
              flush=True)


if __name__ == "__main__":
    main()
