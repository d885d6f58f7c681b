#!/usr/bin/python3
"""Summarise and plot lamina probe files (probe_<name>.csv: time,z,x,y,u_r,u_theta,u_z,v_r).

usage: probe_report.py [--plot OUT.png] [--times 0.002,0.004,0.006,0.008] [--front 2.5,5] LABEL=DIR/probe_theta0.csv ...

For every file it prints the peak radial interface displacement (value, time, z) and the time at which the
pressure-wave front reaches each z in --front: the first output time at which u_r at the probe node nearest
to z exceeds 10% of the run's peak u_r. With --plot it draws u_r(z) at the given times, one panel per time
and one curve per file (the layout of the paper's figure 2)."""
import argparse
import csv
import sys
from collections import defaultdict


def load(path):
    rows = defaultdict(list)
    with open(path) as f:
        for r in csv.DictReader(f):
            rows[float(r["time"])].append((float(r["z"]), float(r["u_r"])))
    for t in rows:
        rows[t].sort()
    return dict(sorted(rows.items()))


def front_time(data, z, threshold):
    for t, pts in data.items():
        zz, ur = min(pts, key=lambda p: abs(p[0] - z))
        if abs(ur) >= threshold:
            return t
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("files", nargs="+", help="LABEL=path or path")
    ap.add_argument("--plot")
    ap.add_argument("--times", default="0.002,0.004,0.006,0.008")
    ap.add_argument("--front", default="2.5,5")
    a = ap.parse_args()
    runs = []
    for spec in a.files:
        label, _, path = spec.rpartition("=")
        runs.append((label or path, load(path)))
    for label, data in runs:
        peak = max(((abs(ur), ur, t, z) for t, pts in data.items() for z, ur in pts), default=None)
        if peak is None:
            print(f"{label}: no data")
            continue
        _, ur, t, z = peak
        fronts = []
        for zf in (float(s) for s in a.front.split(",")):
            tf = front_time(data, zf, 0.1 * abs(ur))
            fronts.append(f"z={zf:g}: {'not reached' if tf is None else f't={tf:.4g} s'}")
        print(f"{label}: peak u_r = {ur:.4e} cm at t = {t:.4g} s, z = {z:.4g} cm; front (10% of peak) " +
              ", ".join(fronts))
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        times = [float(s) for s in a.times.split(",")]
        fig, axes = plt.subplots(1, len(times), figsize=(4 * len(times), 3.2), sharey=True)
        axes = axes if len(times) > 1 else [axes]
        for ax, t in zip(axes, times):
            for label, data in runs:
                tt = min(data, key=lambda s: abs(s - t))
                z, ur = zip(*data[tt])
                ax.plot(z, ur, label=label)
            ax.set_title(f"t = {t * 1e3:g} ms")
            ax.set_xlabel("z (cm)")
        axes[0].set_ylabel("radial interface displacement (cm)")
        axes[-1].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(a.plot, dpi=120)
        print(f"wrote {a.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
