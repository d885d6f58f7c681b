#!/usr/bin/env python3
"""Summarise and plot the strong- and weak-scaling runs of bench/scaling.sh (docs/hpc.md "Scaling").

usage: plot_scaling.py RESULTS_DIR [--no-plot] [--title TEXT] [-o PNG]

RESULTS_DIR (default bench/results/scaling) holds <label>/<series>/np<N>/ (bench/scaling.sh; the older layout
strong/np<N>/ and weak/np<N>/ is read too), one run each with its meta, steps.csv, mem.<rank> and, when lamina
wrote them, timings.csv (solver/timings.h) and run.json. Per run it takes:
  counts    Newton iterations per step, GMRES iterations per Newton iteration (steps.csv newton_iterations
            and linear_iterations, summed over the steps) and the retries (steps.csv retries, summed)
  memory    the peak resident set of every rank (mem.<rank>: /usr/bin/time %M, kB; MB = 2^20 bytes): rank 0,
            the max and the mean of the other ranks, the sum, and max over all ranks / mean of the others
  seconds   per step: the median of steps.csv wall_seconds over the steps after the first (the first carries
            the set-up), flagged "oversubscribed" when the run had more ranks than cores (meta); per phase:
            timings.csv max over the ranks of total, assembly, prec_setup, gmres, io (else steps.csv sums)
  DoFs      run.json (dofs.total), else timings.csv, else the log line "DoFs: ..., total N"
  load      the 1-minute load average and the number of lamina processes of other jobs at the start and the end
            of the run (file load)
Writes
  RESULTS_DIR/summary.csv           one row per run of every label and series
  RESULTS_DIR/<label>/<series>.csv  per series, with speed-up / efficiency per phase relative to the smallest
                                    rank count (strong: S = n0 T(n0)/T(n), E = S/n; weak: E = T(n0)/T(n))
and, unless --no-plot or without matplotlib, RESULTS_DIR/scaling_gmres.png (GMRES per Newton against the
rank count, one panel per series kind, one line per label) and RESULTS_DIR/scaling_memory.png (per-rank peak
memory: rank 0, max and mean of the other ranks). -o PNG also draws the per-series speed-up / efficiency /
iteration panels of the earlier version (meaningful only where no run is oversubscribed).
"""
import argparse
import csv
import json
import os
import re
import statistics
import sys

PHASES = [("total", "time loop"), ("assembly", "assembly"), ("prec_setup", "FaCSI set-up"), ("gmres", "GMRES")]
STEPS_COLUMNS = {"total": "wall_seconds", "assembly": "assembly_seconds", "prec_setup": "prec_setup_seconds",
                 "gmres": "gmres_seconds"}
NAN = float("nan")


def read_csv(path):
    if not os.path.isfile(path):
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(x, default=NAN):
    try:
        return float(x)
    except (TypeError, ValueError):
        return default


def read_text(path, default=""):
    try:
        with open(path, errors="replace") as f:
            return f.read().strip()
    except OSError:
        return default


def read_meta(rdir):
    meta = {}
    for line in read_text(os.path.join(rdir, "meta")).splitlines():
        k, _, v = line.partition("=")
        meta[k.strip()] = v.strip()
    return meta


def read_mem(rdir):
    """Peak resident MB per rank from mem.<rank> (the last line of /usr/bin/time -f %M: kB)."""
    mem = {}
    for name in os.listdir(rdir):
        m = re.fullmatch(r"mem\.(\d+)", name)
        if not m:
            continue
        lines = read_text(os.path.join(rdir, name)).splitlines()
        kb = num(lines[-1]) if lines else NAN
        if kb == kb:
            mem[int(m.group(1))] = kb / 1024.0
    return mem


def read_run(rdir, ranks, label="", series=""):
    """One run's numbers (counts and memory are there even for a failed run, as far as it got)."""
    meta = read_meta(rdir)
    run = {"label": meta.get("label", label), "series": meta.get("series", series),
           "mode": meta.get("mode", series.split("-")[0]), "ranks": int(meta.get("ranks", ranks)),
           "refinement": meta.get("refinement", ""), "n_axial": meta.get("n_axial", ""),
           "cores": meta.get("cores", ""), "options": meta.get("options", ""),
           "status": read_text(os.path.join(rdir, "status"), "?"),
           "wall_seconds": num(read_text(os.path.join(rdir, "wall_seconds")))}
    load = read_text(os.path.join(rdir, "load")).split()
    if len(load) >= 4:  # "l1 l5 l15 [running/tasks] foreign=N waited=S foreign_end=M" (N, M: lamina processes
        #                   of other jobs at the start and end); the first files: "l1 l5 l15 K", K a count of
        #                   "lamina run" command lines that included 3 of the run's own wrappers
        run["load1"] = num(load[0])
        for tok in load[3:]:
            if tok.startswith("foreign="):
                run["other_lamina"] = int(num(tok[8:], 0))
            elif tok.startswith("foreign_end="):
                run["other_lamina_end"] = int(num(tok[12:], 0))
            elif "/" in tok:
                run["tasks_running"] = int(num(tok.split("/")[0], 0))
        if "other_lamina" not in run and "=" not in load[3] and "/" not in load[3]:
            run["other_lamina"] = max(int(num(load[3], 0)) - 3, 0)
    over = meta.get("oversubscribed")
    if over is None and run["cores"]:
        over = "1" if run["ranks"] > int(run["cores"]) else "0"
    run["oversubscribed"] = over == "1"
    mem = read_mem(rdir)
    if mem:
        others = [v for k, v in mem.items() if k != 0]
        run["mem_ranks"] = len(mem)
        run["rank0_peak_mb"] = mem.get(0, NAN)
        run["sum_peak_mb"] = sum(mem.values())
        if others:
            run["others_max_peak_mb"] = max(others)
            run["others_mean_peak_mb"] = sum(others) / len(others)
            run["max_over_mean_others"] = max(mem.values()) / run["others_mean_peak_mb"]
    dofs = None
    try:
        with open(os.path.join(rdir, "run.json")) as f:
            dofs = int(json.load(f)["dofs"]["total"])
    except (OSError, KeyError, TypeError, ValueError):
        pass
    steps = read_csv(os.path.join(rdir, "steps.csv"))
    timings = read_csv(os.path.join(rdir, "timings.csv"))
    if not dofs and timings:
        dofs = int(num(timings[0].get("dofs"), 0)) or None
    if not dofs and os.path.isfile(os.path.join(rdir, "log.txt")):
        m = re.search(r"DoFs: .*?total (\d+)", read_text(os.path.join(rdir, "log.txt")))
        dofs = int(m.group(1)) if m else None
    run["dofs"] = dofs
    run["dofs_per_rank"] = dofs / run["ranks"] if dofs else NAN
    run["steps"] = len(steps)
    if not steps:
        return run
    newton = sum(num(r.get("newton_iterations"), 0) for r in steps)
    linear = sum(num(r.get("linear_iterations"), 0) for r in steps)
    run["newton_per_step"] = newton / len(steps)
    run["gmres_per_newton"] = linear / newton if newton else NAN
    run["retries"] = int(sum(num(r.get("retries"), 0) for r in steps))
    later = [num(r.get("wall_seconds")) for r in steps[1:]]
    later = [t for t in later if t == t]
    run["seconds_per_step"] = statistics.median(later) if later else NAN
    run["first_step_seconds"] = num(steps[0].get("wall_seconds"))
    run["time_flag"] = "oversubscribed" if run["oversubscribed"] else ""
    if timings:
        t = timings[0]
        run["source"] = "timings.csv"
        for p, _ in PHASES + [("io", "")]:
            run[p + "_s"] = num(t.get(p + "_max"))
        run["assembly_imbalance"] = num(t.get("assembly_max")) / num(t.get("assembly_mean"), NAN)
    else:
        run["source"] = "steps.csv"
        for p, col in STEPS_COLUMNS.items():
            run[p + "_s"] = sum(num(r.get(col), 0) for r in steps)
    return run


def summarise(mode, runs):
    ok = [r for r in runs if r.get("steps")]
    if not ok:
        return runs
    base = min(ok, key=lambda r: r["ranks"])
    n0 = base["ranks"]
    for r in ok:
        for p, _ in PHASES:
            t, t0 = r.get(p + "_s", NAN), base.get(p + "_s", NAN)
            if mode == "strong":
                s = n0 * t0 / t if t > 0 else NAN
                e = s / r["ranks"]
            else:
                e = t0 / t if t > 0 else NAN
                s = r["ranks"] * e
            r[p + "_speedup"], r[p + "_efficiency"] = s, e
    return runs


SUMMARY = ["label", "mode", "series", "refinement", "n_axial", "ranks", "cores", "status", "dofs", "dofs_per_rank",
           "steps", "newton_per_step", "gmres_per_newton", "retries", "rank0_peak_mb", "others_max_peak_mb",
           "others_mean_peak_mb", "sum_peak_mb", "max_over_mean_others", "seconds_per_step", "time_flag",
           "first_step_seconds", "wall_seconds", "load1", "tasks_running", "other_lamina", "other_lamina_end", "options"]
SERIES = (["ranks", "status", "oversubscribed", "source", "dofs", "dofs_per_rank", "steps", "newton_per_step",
           "gmres_per_newton", "seconds_per_step"] + [p + "_s" for p, _ in PHASES] + ["io_s", "assembly_imbalance"] +
          [p + "_speedup" for p, _ in PHASES] + [p + "_efficiency" for p, _ in PHASES])


def fmt(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return "" if v != v else f"{v:.6g}"
    return str(v)


def write_csv(path, columns, runs):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for r in runs:
            w.writerow([fmt(r.get(c)) for c in columns])


def find_runs(results):
    """{(label, series): [run, ...]} from <label>/<series>/np<N>/ and the older <mode>/np<N>/."""
    found = {}
    for root, dirs, _ in os.walk(results):
        for d in dirs:
            m = re.fullmatch(r"np(\d+)", d)
            if not m:
                continue
            rel = os.path.relpath(root, results).split(os.sep)
            if len(rel) >= 2:
                label, series = rel[-2], rel[-1]
            else:
                label, series = "", rel[-1]
            run = read_run(os.path.join(root, d), int(m.group(1)), label, series)
            found.setdefault((run["label"], run["series"]), []).append(run)
        dirs[:] = [d for d in dirs if not re.fullmatch(r"np\d+", d)]
    for runs in found.values():
        runs.sort(key=lambda r: r["ranks"])
    return found


def series_kind(series):
    """strong-r2-a10 -> 'strong, refinement 2'; weak-r1-a10 -> 'weak (from refinement 1, n_axial 10)'."""
    m = re.fullmatch(r"(strong|weak)-r(\d+)-a(\d+)", series)
    if not m:
        return series
    if m.group(1) == "strong":
        return f"strong, refinement {m.group(2)}" + ("" if m.group(3) == "10" else f", n_axial {m.group(3)}")
    return f"weak (base: refinement {m.group(2)}, n_axial {m.group(3)})"


def xaxis(ax, n):
    ax.set_xscale("log", base=2)
    ax.set_xticks(n)
    ax.set_xticklabels([str(k) for k in n])
    ax.set_xlabel("MPI ranks")
    ax.grid(True, alpha=0.3)


def plot_overview(found, outdir, title, plt):
    kinds = sorted({series_kind(s) for (_, s) in found}, key=lambda k: (not k.startswith("strong"), k))
    labels = sorted({lab for (lab, _) in found}, key=lambda x: (x != "default", x))
    colours = {lab: f"C{i}" for i, lab in enumerate(labels)}
    written = []
    for what in ("gmres", "memory"):
        fig, axes = plt.subplots(1, len(kinds), figsize=(5.6 * len(kinds), 5.2), squeeze=False)
        for ax, kind in zip(axes[0], kinds):
            alln = set()
            for (lab, s), runs in sorted(found.items()):
                if series_kind(s) != kind:
                    continue
                c = colours[lab]
                if what == "gmres":
                    ok = [r for r in runs if r.get("steps") and r.get("gmres_per_newton") == r.get("gmres_per_newton")]
                    if not ok:
                        continue
                    n = [r["ranks"] for r in ok]
                    alln |= set(n)
                    ax.plot(n, [r["gmres_per_newton"] for r in ok], "o-", color=c, label=lab)
                else:
                    ok = [r for r in runs if r.get("rank0_peak_mb") == r.get("rank0_peak_mb") and "rank0_peak_mb" in r]
                    if not ok:
                        continue
                    n = [r["ranks"] for r in ok]
                    alln |= set(n)
                    ax.plot(n, [r["rank0_peak_mb"] for r in ok], "o-", color=c, label=f"{lab}: rank 0")
                    o = [r for r in ok if "others_max_peak_mb" in r]
                    if o:
                        ax.plot([r["ranks"] for r in o], [r["others_max_peak_mb"] for r in o], "^--", color=c,
                                label=f"{lab}: max of ranks 1..N-1")
                        ax.plot([r["ranks"] for r in o], [r["others_mean_peak_mb"] for r in o], "v:", color=c,
                                label=f"{lab}: mean of ranks 1..N-1")
            if what == "gmres":
                ax.set_ylabel("GMRES iterations per Newton iteration")
                ax.set_ylim(bottom=0)
            else:
                ax.set_ylabel("peak resident memory per rank (MB)")
                ax.set_yscale("log")
                from matplotlib.ticker import ScalarFormatter
                ax.yaxis.set_major_formatter(ScalarFormatter())
                ax.yaxis.set_minor_formatter(ScalarFormatter())
                ax.tick_params(axis="y", which="minor", labelsize=7)
            ax.set_title(kind)
            if alln:
                xaxis(ax, sorted(alln))
            ax.legend(fontsize=6, framealpha=0.6)
        sup = {"gmres": "GMRES per Newton iteration", "memory": "per-rank peak memory (/usr/bin/time %M)"}[what]
        fig.suptitle((title + ": " if title else "") + sup + "\n(ranks > cores oversubscribed; counts and memory are exact)",
                     fontsize=10)
        fig.tight_layout()
        png = os.path.join(outdir, f"scaling_{what}.png")
        fig.savefig(png, dpi=100)
        plt.close(fig)
        print(f"wrote {png}")
        written.append(png)
    return written


def plot_series(found, png, title, plt):
    """The earlier per-series panels: speed-up or seconds per step, efficiency, iterations."""
    rows = [(k, [r for r in v if r.get("steps")]) for k, v in sorted(found.items())]
    rows = [(k, v) for k, v in rows if v]
    if not rows:
        return False
    fig, axes = plt.subplots(len(rows), 3, figsize=(15, 4.2 * len(rows)), squeeze=False)
    for row, ((lab, s), runs) in zip(axes, rows):
        mode = runs[0]["mode"]
        n = [r["ranks"] for r in runs]
        ax = row[0]
        if mode == "strong":
            for p, label in PHASES:
                ax.plot(n, [r[p + "_speedup"] for r in runs], "o-", label=label)
            ax.plot(n, n, "k--", lw=1, label="ideal")
            ax.set_ylabel("speed-up")
        else:
            for p, label in PHASES:
                ax.plot(n, [r[p + "_s"] / r["steps"] for r in runs], "o-", label=label)
            ax.set_ylabel("seconds per time step")
        ax.set_title(f"{lab} {s}")
        ax = row[1]
        for p, label in PHASES:
            ax.plot(n, [r[p + "_efficiency"] for r in runs], "o-", label=label)
        ax.axhline(1.0, color="k", ls="--", lw=1)
        ax.set_ylabel("parallel efficiency")
        ax.set_ylim(bottom=0)
        ax = row[2]
        ax.plot(n, [r["gmres_per_newton"] for r in runs], "o-", label="GMRES per Newton iteration")
        ax.plot(n, [r["newton_per_step"] for r in runs], "s-", label="Newton per time step")
        ax.set_ylabel("iterations")
        ax.set_ylim(bottom=0)
        for ax in row:
            xaxis(ax, n)
            ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(png, dpi=100)
    plt.close(fig)
    print(f"wrote {png}")
    return True


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("results", nargs="?", default=os.path.join(os.path.dirname(os.path.dirname(
        os.path.abspath(__file__))), "bench", "results", "scaling"))
    ap.add_argument("-o", "--output", help="also draw the per-series speed-up panels to this PNG")
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    found = find_runs(a.results)
    if not found:
        sys.exit(f"plot_scaling.py: no runs (<label>/<series>/np<N>/) in {a.results}")
    allruns = []
    for (lab, s), runs in sorted(found.items()):
        summarise(runs[0]["mode"], runs)
        allruns += runs
        path = os.path.join(a.results, lab, s + ".csv") if lab else os.path.join(a.results, s + ".csv")
        write_csv(path, SERIES, runs)
    path = os.path.join(a.results, "summary.csv")
    write_csv(path, SUMMARY, allruns)
    print(f"wrote {path}")
    for r in allruns:
        g = r.get("gmres_per_newton", NAN)
        print(f"  {r['label']:>8} {r['series']:<14} {r['ranks']:>4} ranks: status {r['status']}, DoFs {r['dofs']}, "
              f"Newton/step {r.get('newton_per_step', NAN):.2f}, GMRES/Newton {g:.2f}, rank 0 "
              f"{r.get('rank0_peak_mb', NAN):.0f} MB, others max {r.get('others_max_peak_mb', NAN):.0f} MB, "
              f"{r.get('seconds_per_step', NAN):.2f} s/step {r.get('time_flag', '')}")
    if a.no_plot:
        return 0
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plot_scaling.py: matplotlib not available: no plot (the summary CSVs are written)", file=sys.stderr)
        return 0
    plot_overview(found, a.results, a.title, plt)
    if a.output:
        plot_series(found, a.output, a.title, plt)
    return 0


if __name__ == "__main__":
    sys.exit(main())
