#!/usr/bin/python3
"""Make the paper's figures from lamina runs (docs/cases.md "Figures").

usage: scripts/figures.py [options] CASE|all
  CASE: tube-h    figures 2 and 3 (example 4.1: the h sweep of data/tube.ini to 10 ms)
        stenosis  figures 7, 8, 9 and 10 (section 4.2: data/stenosis_case1..4.ini)
        stented   figures 12, 13, 14 and 15 (section 4.3: data/stented.ini)
options:
  --run           run the cases whose outputs are missing (mpiexec -n RANKS build/apps/lamina run ...)
  --ranks N       ranks for --run (default 2)
  --runs DIR      where the runs write (default out/figures; one directory per run)
  --out DIR       where the PNGs go (default docs/figures)
  --set K=V       extra -s override for every run (repeatable), e.g. --set time.end=0.4
  --cycle K       plot the paper's times t within cardiac cycle K (t + K*period; default: the last cycle
                  that the output covers, so a run of two cycles plots the second)
  --period T      cardiac period (default: output.cycle of the run, else 0.8 s)
  --no-3d         skip the ParaView views (figures 3, 10, 12-15)
Line plots use matplotlib on the probe files (probe_theta<deg>.csv: time,z,x,y,u_r,u_theta,u_z,v_r); the 3D
views run scripts/pv_views.py with pvpython under xvfb-run (a 24-bit screen). A time that the output does
not contain is drawn at the nearest output time, and the title says so. Exit status 0 when every figure
was written, 1 otherwise (each missing figure is named)."""
import argparse
import configparser
import csv
import math
import os
import shutil
import subprocess
import sys
import time
from collections import defaultdict

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
H_PERCENT = [80, 60, 40, 20, 10, 5, 0]  # paper section 4.1: h as a percentage of h + H = 0.1 cm
STENOSIS_CASES = [
    ("case1", "1: thick only, uniform E"),
    ("case2", "2: thick only, variable E"),
    ("case3", "3: two layers, uniform E"),
    ("case4", "4: two layers, variable E"),
]


def parse():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("case", choices=["tube-h", "stenosis", "stented", "all"])
    ap.add_argument("--run", action="store_true")
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--runs", default=os.path.join(ROOT, "out", "figures"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "figures"))
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--cycle", type=int, default=None)
    ap.add_argument("--period", type=float, default=None)
    ap.add_argument("--no-3d", dest="no3d", action="store_true")
    return ap.parse_args()


# ---- runs ------------------------------------------------------------------------------------------
def run_case(a, ini, outdir, extra):
    """Run one case unless its outputs exist (steps.csv with a final 'done' status in run.json)."""
    if os.path.exists(os.path.join(outdir, "run.json")) and os.path.exists(os.path.join(outdir, "steps.csv")):
        return True
    if not a.run:
        print("figures: no output in %s (use --run to compute it)" % outdir, file=sys.stderr)
        return False
    exe = os.path.join(ROOT, "build", "apps", "lamina")
    cmd = ["mpiexec", "-n", str(a.ranks), exe, "run", ini, "-s", "output.directory=" + outdir]
    for s in list(extra) + list(a.set):
        cmd += ["-s", s]
    print("figures: running " + " ".join(cmd), flush=True)
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    t0 = time.time()
    rc = subprocess.call(cmd, env=env)
    print("figures: %s finished with status %d in %.1f s" % (ini, rc, time.time() - t0), flush=True)
    return rc == 0


def run_config(outdir):
    """The effective configuration of a run (run.ini, every key)."""
    cp = configparser.ConfigParser(inline_comment_prefixes=(";", "#"), strict=False)
    cp.read(os.path.join(outdir, "run.ini"))
    return cp


def cfg_float(cp, section, key, default):
    try:
        return float(cp.get(section, key))
    except (configparser.Error, ValueError):
        return default


# ---- probe files -----------------------------------------------------------------------------------
def load_probe(path):
    """{time: [(z, row dict)] sorted by z}."""
    rows = defaultdict(list)
    with open(path) as f:
        for r in csv.DictReader(f):
            rows[float(r["time"])].append((float(r["z"]), {k: float(v) for k, v in r.items()}))
    for t in rows:
        rows[t].sort(key=lambda p: p[0])
    return dict(sorted(rows.items()))


def at_time(data, t):
    """(time actually used, rows) nearest to t."""
    tt = min(data, key=lambda s: abs(s - t))
    return tt, data[tt]


def cycle_times(times, data_end, period, cycle):
    """Shift the paper's in-cycle times into cycle k: the requested one, else the last cycle whose latest
    plotted time the output reaches (k = 0 if none does: nearest outputs are drawn)."""
    k = cycle if cycle is not None else max(0, int(math.floor((data_end - max(times)) / period + 1e-9)))
    return [t + k * period for t in times], k


def plot_lines(panels, curves, field, ylabel, title, out, paper_times=None):
    """One panel per time, one curve per (label, probe data)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.6), squeeze=False)
    for ax, t, pt in zip(axes[0], panels, paper_times or panels):
        used = []
        for label, data in curves:
            tt, rows = at_time(data, t)
            used.append(tt)
            ax.plot([p[0] for p in rows], [p[1][field] for p in rows], label=label, lw=1.4)
        note = "" if all(abs(u - t) < 1e-9 for u in used) else " (nearest output %.4g s)" % used[0]
        ax.set_title("t = %.4g s%s" % (pt, note), fontsize=10)
        ax.set_xlabel("z (cm)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 7), fontsize=9)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, 0.1, 1, 0.93))
    fig.savefig(out, dpi=110)
    plt.close(fig)
    print("figures: wrote " + out)
    return True


# ---- ParaView views ----------------------------------------------------------------------------------
def pv_view(xdmf, t, out, **kw):
    if shutil.which("pvpython") is None or shutil.which("xvfb-run") is None:
        print("figures: pvpython/xvfb-run not installed (scripts/install-deps.sh --figures); skipping " + out,
              file=sys.stderr)
        return False
    cmd = ["xvfb-run", "-a", "-s", "-screen 0 1920x1080x24", "pvpython", os.path.join(ROOT, "scripts", "pv_views.py"),
           "--xdmf", xdmf, "--time", repr(t), "--out", out]
    for k, v in kw.items():
        if v is not None:
            cmd += ["--" + k, str(v)]
    if os.path.exists(out):
        os.remove(out)
    for attempt in range(3):  # xvfb-run -a can race for a display number: retry
        subprocess.call(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if os.path.exists(out):
            print("figures: wrote " + out)
            return True
        time.sleep(2)
    print("figures: ParaView failed for " + out, file=sys.stderr)
    return False


def montage(images, titles, out, ncol):
    """Put PNGs into one figure (matplotlib)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt
    have = [(i, t) for i, t in zip(images, titles) if os.path.exists(i)]
    if not have:
        return False
    nrow = (len(have) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(6 * ncol, 2.9 * nrow), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (img, title) in zip(axes.flat, have):
        ax.imshow(mpimg.imread(img))
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    for img, _ in have:
        os.remove(img)
    print("figures: wrote " + out)
    return len(have) == len(images)


# ---- the three studies ---------------------------------------------------------------------------
def tube_h(a):
    """Figures 2 and 3: h = 80..0 % of h_tot = 0.1 cm (H = h_tot - h), data/tube.ini physics to 10 ms."""
    ini = os.path.join(ROOT, "data", "tube.ini")
    curves, ok = [], True
    for pc in H_PERCENT:
        h = 0.1 * pc / 100.0
        d = os.path.join(a.runs, "tube_h%02d" % pc)
        ok &= run_case(a, ini, d, ["membrane.thickness=%g" % h, "mesh.wall_thickness=%g" % (0.1 - h)])
        p = os.path.join(d, "probe_theta0.csv")
        if os.path.exists(p):
            curves.append(("h = %g cm (%d%%)" % (h, pc), load_probe(p)))
    if not curves:
        return False
    times = [0.002, 0.004, 0.006, 0.008]
    ok &= plot_lines(times, curves, "u_r", "radial interface displacement (cm)",
                     "Figure 2: radial interface displacement for different h", os.path.join(a.out, "fig02_tube_h.png"))
    if not a.no3d:
        imgs, titles = [], []
        for pc in H_PERCENT:
            d = os.path.join(a.runs, "tube_h%02d" % pc)
            img = os.path.join(a.out, "_fig03_h%02d.png" % pc)
            if pv_view(os.path.join(d, "wall.xdmf"), 0.008, img, scale=15, clip=90, color="magnitude",
                       title="h = %d%%" % pc, size="1400,500", range="0,0.012"):
                imgs.append(img), titles.append("h = %g cm" % (0.1 * pc / 100.0))
        ok &= montage(imgs, titles, os.path.join(a.out, "fig03_tube_h_clip.png"), 2)
    return ok


def stenosis(a):
    """Figures 7-10: the four structure models of section 4.2 along the probe line over the plaque."""
    curves, ok, d4 = [], True, None
    for name, label in STENOSIS_CASES:
        d = os.path.join(a.runs, "stenosis_" + name)
        ok &= run_case(a, os.path.join(ROOT, "data", "stenosis_%s.ini" % name), d, [])
        probe = probe_file(d)
        if probe:
            curves.append((label, load_probe(probe)))
        if name == "case4":
            d4 = d
    if not curves:
        return False
    cp = run_config(d4 or os.path.join(a.runs, "stenosis_case1"))
    period = a.period or cfg_float(cp, "output", "cycle", 0.0) or 0.8
    end = max(max(c[1]) for c in curves)
    paper7, paper8, paper9 = [0.1, 0.3, 0.7], [0.1, 0.3, 0.5, 0.7], [0.1, 0.3]
    t7, k = cycle_times(paper7, end, period, a.cycle)
    t8, _ = cycle_times(paper8, end, period, k)
    t9, _ = cycle_times(paper9, end, period, k)
    cyc = " (cycle %d)" % (k + 1)
    ok &= plot_lines(t7, curves, "u_r", "radial displacement (cm)", "Figure 7: radial interface displacement" + cyc,
                     os.path.join(a.out, "fig07_stenosis_ur.png"), paper7)
    ok &= plot_lines(t8, curves, "v_r", "radial velocity (cm/s)", "Figure 8: radial interface velocity" + cyc,
                     os.path.join(a.out, "fig08_stenosis_vr.png"), paper8)
    c4 = [c for c in curves if c[0].startswith("4")]
    if c4:
        comps = [("radial", c4[0][1], "u_r"), ("azimuthal", c4[0][1], "u_theta"), ("axial", c4[0][1], "u_z")]
        ok &= plot_components(t9, paper9, comps, os.path.join(a.out, "fig09_stenosis_case4_components.png"), cyc)
    else:
        ok = False
    if not a.no3d and d4:
        angle = probe_angle(d4)
        imgs = []
        for tp, tag in [(0.25, "a"), (0.75, "b")]:
            t = tp + k * period
            img = os.path.join(a.out, "_fig10%s.png" % tag)
            pv_view(os.path.join(d4, "wall.xdmf"), t, img, scale=50, clip=angle, color="magnitude",
                    title="case 4", size="1600,500")
            imgs.append(img)
        end = load_steps_end(d4)
        ok &= montage(imgs, ["(a) %s (systole)" % tlabel(0.25, 0.25 + k * period, end),
                             "(b) %s (diastole)" % tlabel(0.75, 0.75 + k * period, end)],
                      os.path.join(a.out, "fig10_stenosis_case4_clip.png"), 1)
    return ok


def plot_components(times, paper, comps, out, cyc):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(times), figsize=(5 * len(times), 3.6), squeeze=False)
    for ax, t, pt in zip(axes[0], times, paper):
        for label, data, field in comps:
            tt, rows = at_time(data, t)
            ax.plot([p[0] for p in rows], [p[1][field] for p in rows], label=label)
        ax.set_title("t = %.4g s%s" % (pt, "" if abs(tt - t) < 1e-9 else " (nearest output %.4g s)" % tt), fontsize=10)
        ax.set_xlabel("z (cm)")
        ax.set_ylabel("interface displacement (cm)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=9)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    fig.suptitle("Figure 9: case 4, displacement components along the probe line" + cyc, fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(out, dpi=110)
    plt.close(fig)
    print("figures: wrote " + out)
    return True


def probe_file(d):
    if not os.path.isdir(d):
        return None
    ps = sorted(f for f in os.listdir(d) if f.startswith("probe_theta") and f.endswith(".csv"))
    return os.path.join(d, ps[0]) if ps else None


def probe_angle(d):
    p = probe_file(d)
    return float(os.path.basename(p)[len("probe_theta"):-4]) if p else 0.0


def stented(a):
    """Figures 12-15: the stented artery (section 4.3)."""
    d = os.path.join(a.runs, "stented")
    ok = run_case(a, os.path.join(ROOT, "data", "stented.ini"), d, [])
    if a.no3d or not os.path.exists(os.path.join(d, "wall.xdmf")):
        return ok and a.no3d
    cp = run_config(d)
    period = a.period or cfg_float(cp, "output", "cycle", 0.0) or 0.8
    z0 = cfg_float(cp, "stent", "start", 2.0)
    zl = cfg_float(cp, "stent", "length", 2.0)
    steps = load_steps_end(d)
    k = a.cycle if a.cycle is not None else max(0, int((steps - 0.75) // period)) if steps else 0
    w = os.path.join(d, "wall.xdmf")
    angle = probe_angle(d)
    imgs, titles = [], []
    for tp in (0.3, 0.7):
        for view in ("exterior", "interior"):
            img = os.path.join(a.out, "_fig12_%g_%s.png" % (tp, view))
            pv_view(w, tp + k * period, img, scale=50, color="magnitude", view=view,
                    clip=None if view == "exterior" else angle, size="1600,500")
            imgs.append(img), titles.append("%s, %s" % (tlabel(tp, tp + k * period, steps), view))
    ok &= montage(imgs, titles, os.path.join(a.out, "fig12_stented_magnitude.png"), 2)
    zs = "%g,%g,%g" % (z0 + 0.05 * zl, z0 + 0.5 * zl, z0 + 0.95 * zl)
    img = os.path.join(a.out, "_fig13.png")
    pv_view(w, 0.3 + k * period, img, scale=50, color="magnitude", slices=zs, size="1800,600")
    ok &= montage([img], ["proximal, central, distal cross sections, " + tlabel(0.3, 0.3 + k * period, steps)],
                  os.path.join(a.out, "fig13_stented_sections.png"), 1)
    imgs = []
    for tp in (0.25, 0.3, 0.75):
        img = os.path.join(a.out, "_fig14_%g.png" % tp)
        pv_view(w, tp + k * period, img, scale=50, color="axial", view="interior", clip=angle, size="1600,500")
        imgs.append(img)
    ok &= montage(imgs, ["(%s) %s" % (c, tlabel(tp, tp + k * period, steps)) for c, tp in zip("abc", (0.25, 0.3, 0.75))],
                  os.path.join(a.out, "fig14_stented_axial.png"), 1)
    imgs, titles = [], []
    for tp in (0.3, 0.35):
        img = os.path.join(a.out, "_fig15_%g_front.png" % tp)
        pv_view(w, tp + k * period, img, scale=50, color="axial", slices="%g" % (z0 + 0.05 * zl), size="900,700")
        imgs.append(img), titles.append("%s, front" % tlabel(tp, tp + k * period, steps))
        img = os.path.join(a.out, "_fig15_%g_side.png" % tp)
        pv_view(w, tp + k * period, img, scale=50, color="axial", clip=angle, view="side", size="1600,500")
        imgs.append(img), titles.append("%s, side" % tlabel(tp, tp + k * period, steps))
    ok &= montage(imgs, titles, os.path.join(a.out, "fig15_stented_proximal_axial.png"), 2)
    return ok


def tlabel(tp, t, end):
    """Panel title of paper time tp drawn at run time t; says so when the output ends before t."""
    return "t = %g s" % tp + ("" if t <= end + 1e-9 else " (output ends at %g s: drawn there)" % end)


def load_steps_end(d):
    try:
        with open(os.path.join(d, "steps.csv")) as f:
            rows = list(csv.DictReader(f))
        return float(rows[-1]["time"]) if rows else 0.0
    except (OSError, KeyError, ValueError):
        return 0.0


def main():
    a = parse()
    os.makedirs(a.out, exist_ok=True)
    os.makedirs(a.runs, exist_ok=True)
    todo = ["tube-h", "stenosis", "stented"] if a.case == "all" else [a.case]
    fn = {"tube-h": tube_h, "stenosis": stenosis, "stented": stented}
    ok = True
    for c in todo:
        good = fn[c](a)
        if not good:
            print("figures: %s: some figures are missing (see the messages above)" % c, file=sys.stderr)
        ok &= bool(good)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
