#!/usr/bin/python3
"""Benchmark driver for lamina run (issue 4): runs cases, reads their steps.csv, writes a CSV and a
markdown table.

usage: run_cases.py NAME CASE.ini --ranks 1,2 --set KEY=VALUE ... --vary KEY=V1,V2,... [--steps N]
       [--zip KEY=V1,V2,... --zip KEY2=W1,W2,...]   (zipped keys vary together: (V1,W1), (V2,W2), ...)

Every combination of --ranks and the --vary values is run (the --set overrides apply to all) with
`mpiexec -n R build/apps/lamina run CASE.ini -s ...`, for the first N time steps (time.end = N dt).
From steps.csv it computes per run: DoFs (from the log), mean Newton iterations per step, mean GMRES
iterations per Newton iteration (linear_iterations / newton_iterations), and the mean time per step
split into assembly, preconditioner set-up, GMRES (or direct solve) and total. Results go to
bench/results/NAME.csv and bench/results/NAME.md (with the machine line)."""
import argparse
import csv
import itertools
import os
import platform
import re
import subprocess
import sys
import time

SRC = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LAMINA = os.path.join(SRC, "build", "apps", "lamina")


def machine():
    model = ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{platform.machine()}, {os.cpu_count()} cores, {model}, {time.strftime('%Y-%m-%d')}"


def mean(xs):
    return sum(xs) / len(xs) if xs else float("nan")


def run_one(case, ranks, sets, steps, outdir):
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    cmd = ["mpiexec", "-n", str(ranks), LAMINA, "run", case, "-s", f"output.directory={outdir}",
           "-s", "output.every=1000000"]
    for s in sets:
        cmd += ["-s", s]
    if steps:
        dt = None
        for s in sets:
            if s.startswith("time.dt="):
                dt = float(s.split("=", 1)[1])
        dt = dt or 5e-4
        cmd += ["-s", f"time.end={steps * dt:.10g}"]
    t0 = time.time()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.time() - t0
    log = p.stdout + p.stderr
    if p.returncode != 0:
        return {"status": f"failed ({p.returncode}): " + log.strip().splitlines()[-1] if log.strip() else "failed"}
    m = re.search(r"DoFs: (.*?), total (\d+)", log)
    rows = list(csv.DictReader(open(os.path.join(outdir, "steps.csv"))))
    newton = [float(r["newton_iterations"]) for r in rows]
    lin = [float(r.get("linear_iterations", 0) or 0) for r in rows]
    col = lambda k: [float(r[k]) for r in rows if k in r and r[k] != ""]
    res = {
        "status": "ok",
        "dofs": int(m.group(2)) if m else -1,
        "dofs_fields": m.group(1) if m else "",
        "steps": len(rows),
        "newton_per_step": mean(newton),
        "gmres_per_newton": sum(lin) / sum(newton) if sum(newton) else float("nan"),
        "gmres_max_per_newton": max((l / n for l, n in zip(lin, newton) if n), default=float("nan")),
        "assembly_s": mean(col("assembly_seconds")),
        "prec_setup_s": mean(col("prec_setup_seconds")),
        "gmres_s": mean(col("gmres_seconds")),
        "solve_s": mean(col("solve_seconds")),
        "step_s": mean(col("wall_seconds")),
        "run_s": wall,
    }
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("name")
    ap.add_argument("case")
    ap.add_argument("--ranks", default="1")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--vary", action="append", default=[])
    ap.add_argument("--zip", action="append", default=[])
    ap.add_argument("--steps", type=int, default=3)
    a = ap.parse_args()
    vary = [(kv.split("=", 1)[0], kv.split("=", 1)[1].split(",")) for kv in a.vary]
    if a.zip:
        zipped = [(kv.split("=", 1)[0], kv.split("=", 1)[1].split(",")) for kv in a.zip]
        if len({len(v) for _, v in zipped}) != 1:
            sys.exit("run_cases.py: --zip lists must have the same length")
        vary.append(("+".join(k for k, _ in zipped), ["+".join(t) for t in zip(*[v for _, v in zipped])]))
    keys = [k for k, _ in vary]
    results = []
    os.makedirs(os.path.join(SRC, "bench", "results"), exist_ok=True)
    for ranks in [int(r) for r in a.ranks.split(",")]:
        for combo in itertools.product(*[v for _, v in vary]) if vary else [()]:
            sets = list(a.set)
            for k, v in zip(keys, combo):  # a zipped key "k1+k2" carries values "v1+v2"
                sets += [f"{kk}={vv}" for kk, vv in zip(k.split("+"), v.split("+"))]
            outdir = f"/tmp/lamina-bench/{a.name}/" + "_".join([f"np{ranks}"] + [v for v in combo])
            os.makedirs(outdir, exist_ok=True)
            r = run_one(a.case, ranks, sets, a.steps, outdir)
            r.update({"ranks": ranks, **dict(zip(keys, combo))})
            print(r, flush=True)
            results.append(r)
    cols = ["ranks"] + keys + ["status", "dofs", "steps", "newton_per_step", "gmres_per_newton",
                                "gmres_max_per_newton", "assembly_s", "prec_setup_s", "gmres_s", "solve_s",
                                "step_s", "run_s", "dofs_fields"]
    base = os.path.join(SRC, "bench", "results", a.name)
    with open(base + ".csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in results:
            w.writerow(r)
    fmt = lambda v: f"{v:.3g}" if isinstance(v, float) else str(v)
    with open(base + ".md", "w") as f:
        f.write(f"# {a.name}\n\n`{os.path.relpath(a.case, SRC)}` with " +
                (", ".join(f"`{s}`" for s in a.set) or "its own settings") +
                f", first {a.steps} time steps. Machine: {machine()}. Times are means per time step (s).\n\n")
        shown = cols[:-1]
        f.write("| " + " | ".join(shown) + " |\n|" + "---|" * len(shown) + "\n")
        for r in results:
            f.write("| " + " | ".join(fmt(r.get(c, "")) for c in shown) + " |\n")
    print(f"wrote {base}.csv and {base}.md")
    return 0 if all(r["status"] == "ok" for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
