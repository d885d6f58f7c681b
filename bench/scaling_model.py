#!/usr/bin/env python3
"""Extrapolate lamina's per-rank memory, halo-exchange volume and time per step to large cases and rank counts.

usage: bench/scaling_model.py [--results DIR] [--partition-dir DIR (default RESULTS/partition)] [--config LABEL] [--alpha S] [--beta B/S]
                              [-o CSV]

A model, not a measurement. Every input is printed with the table (and written to <CSV without .csv>_inputs.txt):

1. Memory per rank, fitted to the measured runs of bench/scaling.sh (RESULTS/summary.csv and each run's
   mem.<rank>, the peak resident set of every rank) of the configuration LABEL (default "default"). A label
   starting with "default" contributes its runs on > 2 ranks (where auto = hypre), and the runs labelled
   "hypre" (1-2 ranks) are added, since the target sizes run on >= 64 ranks:
      mem(rank p) = base + b_own * owned_p + b_halo * halo_p                 (p >= 1, least squares, >= 0)
      mem(rank 0) = max(mem(owned_0, halo_0) + g * DoFs_total, base_0 + s_mesh * DoFs_total)
   (rank 0 builds the global mesh at start-up: base_0 and s_mesh from the log line "mesh start-up ...: rank 0
   peak resident A MB (+B MB during the mesh set-up" of every run: base_0 = median(A - B), s_mesh = B / DoFs
   fitted through the origin; g, what rank 0 keeps beyond its part, fitted through the origin)
   owned_p and halo_p are the owned and halo (ghost) DoFs of part p from the partition report of the run's
   case and rank count (`lamina partition`, the same METIS partition as the run), so only the strong-scaling
   runs with a report in PARTITION_DIR/r<R>a<A>/partition_<N>.csv[.gz] (R = mesh.refinement, A = mesh.n_axial of
   data/tube.ini; strong and weak runs) enter the fit. Only runs on more than 2 ranks (hypre S/G: auto) or
   labelled hypre are used.
2. The partitions of the target cases: `lamina partition data/tube.ini --parts 64,256,1024,4096` with
   `-s mesh.refinement=4 -s mesh.n_axial=16` (880,855 DoFs, "0.9M") and `-s mesh.refinement=11
   -s mesh.n_axial=11` (11,858,700 DoFs, "11.9M") (docs/hpc.md "Two paper-sized cases"): per part the owned
   and halo DoFs of every field and the neighbours. The largest predicted rank is the max over the parts.
3. GMRES iterations per Newton iteration: g = C ranks^b DoFs^a (least squares of log2 g over the same runs, hypre
   S/G; a, b >= 0), with the weak series alone (g = C' DoFs^a') as a sensitivity; Newton iterations per step:
   the mean of those runs.
4. Time per step, from the hypre runs on 1-2 ranks (not oversubscribed), the steps after the first (steps.csv):
   per owned DoF of the largest part, the seconds of assembly and FaCSI set-up per Newton iteration (c_nw) and
   of GMRES per GMRES iteration (c_it) (median over those runs); then
      T = newton * [c_nw * own_max + t_nw_comm] + newton * g * [c_it * own_max + t_it_comm]
      t_it_comm = 8 B * sum_f w_f halo_f,max / beta + R * nbr_max * alpha + A * 2 log2(P) * alpha
      t_nw_comm = 8 B * W_nw halo_max / beta + R_nw * nbr_max * alpha
   with halo_f,max the halo of field f on the part with the largest halo, nbr_max the most neighbours, w_f
   the fine-level exchanges of field f per GMRES iteration (operator, block products and the V-cycles of
   S, G, F and S_p), R the neighbour-exchange rounds per GMRES iteration (all AMG levels), A the allreduces per
   GMRES iteration (orthogonalisation, norms, coarse levels), and W_nw, R_nw the same per Newton iteration
   (assembly, the state's halo, the fluid AMG set-up). Default alpha = 1.5 us, beta = 10 GB/s; the counts are
   estimates stated with the output, not measured. Communication and computation are added (no overlap).

Writes the table to CSV (default bench/results/scaling/model.csv) and the per-N partition inputs it read to
<CSV stem>_partition.csv.
"""
import argparse
import csv
import gzip
import math
import os
import re
import statistics
import sys

FIELDS = ["u", "p", "d_s", "lambda", "d_f"]
# fine-level halo exchanges per GMRES iteration per field (see the docstring; estimates)
W_FIELD = {"u": 16.0, "p": 10.0, "d_s": 20.0, "lambda": 4.0, "d_f": 20.0}
ROUNDS_PER_IT = 120.0     # neighbour-exchange rounds per GMRES iteration (every AMG level of the 4 blocks)
ALLREDUCE_PER_IT = 12.0   # allreduces per GMRES iteration
W_NEWTON = 30.0           # full-halo exchange equivalents per Newton iteration (assembly, AMG set-up of F, S_p)
ROUNDS_PER_NEWTON = 400.0  # neighbour rounds per Newton iteration (AMG set-up levels, assembly)
TARGETS = [("0.9M", 4, 16), ("11.9M", 11, 11)]  # name, mesh.refinement, mesh.n_axial (case r<R>a<A>)
TARGET_RANKS = [64, 256, 1024, 4096]


def read_csv(path):
    if not os.path.isfile(path):
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(x, default=float("nan")):
    try:
        return float(x)
    except (TypeError, ValueError):
        return default


def lstsq(rows, y, nonneg=True):
    """Least squares y ~ rows @ x by the normal equations; columns with a negative coefficient are dropped
    (set to 0) and the rest refitted when nonneg."""
    k = len(rows[0])
    active = list(range(k))
    while True:
        a = [[sum(r[i] * r[j] for r in rows) for j in active] for i in active]
        b = [sum(r[i] * yy for r, yy in zip(rows, y)) for i in active]
        x = solve(a, b)
        full = [0.0] * k
        for i, v in zip(active, x):
            full[i] = v
        neg = [i for i, v in zip(active, x) if v < 0 and i != 0]
        if not nonneg or not neg:
            return full
        active.remove(min(neg, key=lambda i: full[i]))


def solve(a, b):
    n = len(b)
    m = [row[:] + [bb] for row, bb in zip(a, b)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[p] = m[p], m[c]
        if abs(m[c][c]) < 1e-300:
            raise ValueError("singular fit")
        for r in range(n):
            if r != c:
                f = m[r][c] / m[c][c]
                for j in range(c, n + 1):
                    m[r][j] -= f * m[c][j]
    return [m[i][n] / m[i][i] for i in range(n)]


def parts_of(pdir, case, n):
    """The per-part rows of `lamina partition` for case r<R>a<A> on n parts (partition_<n>.csv or .csv.gz)."""
    path = os.path.join(pdir, case, f"partition_{n}.csv")
    if os.path.isfile(path):
        rows = read_csv(path)
    elif os.path.isfile(path + ".gz"):
        with gzip.open(path + ".gz", "rt", newline="") as f:
            rows = list(csv.DictReader(f))
    else:
        rows = []
    return [{k: num(v) for k, v in r.items()} for r in rows]


def mem_per_rank(runs_dir, row):
    d = os.path.join(runs_dir, row["label"], row["series"], "np" + row["ranks"])
    mem = {}
    if os.path.isdir(d):
        for name in os.listdir(d):
            m = re.fullmatch(r"mem\.(\d+)", name)
            if m:
                lines = open(os.path.join(d, name)).read().split()
                if lines:
                    mem[int(m.group(1))] = float(lines[-1]) * 1024.0  # bytes
    return mem, d


def case_of(row):
    """The partition-report case name of a run of data/tube.ini: r<refinement>a<n_axial>."""
    if row.get("refinement") and row.get("n_axial"):
        return f"r{row['refinement']}a{row['n_axial']}"
    return None


def hypre_rows(summary, config):
    """The runs whose S and G ran on hypre: config on > 2 ranks (auto) or the label hypre."""
    out = []
    for r in summary:
        if r["status"] != "0":
            continue
        n = int(r["ranks"])
        if (r["label"] == config and (not config.startswith("default") or n > 2)) or r["label"] == "hypre":
            out.append(r)
    return out


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--results", default=os.path.join(here, "results", "scaling"))
    ap.add_argument("--partition-dir", default=None,
                    help="r<R>a<A>/partition_<N>.csv of `lamina partition` (R = mesh.refinement, A = mesh.n_axial)")
    ap.add_argument("--config", default="default", help="label of the measured configuration")
    ap.add_argument("--alpha", type=float, default=1.5e-6, help="latency per message, s")
    ap.add_argument("--beta", type=float, default=10e9, help="bandwidth per rank, bytes/s")
    ap.add_argument("-o", "--output", default=None)
    a = ap.parse_args()
    out_csv = a.output or os.path.join(a.results, "model.csv" if a.config == "default" else f"model_{a.config}.csv")
    a.partition_dir = a.partition_dir or os.path.join(a.results, "partition")
    summary = read_csv(os.path.join(a.results, "summary.csv"))
    if not summary:
        sys.exit(f"scaling_model.py: no {a.results}/summary.csv (run bench/scaling.sh first)")
    runs = hypre_rows(summary, a.config)
    notes = []

    # 1. memory fit
    X, Y, X0, Y0, used = [], [], [], [], []
    for r in runs:
        case = case_of(r)
        if not case:
            continue
        n = int(r["ranks"])
        parts = parts_of(a.partition_dir, case, n) if n > 1 else []
        mem, _ = mem_per_rank(a.results, r)
        if n > 1 and len(parts) != n or len(mem) != n:
            continue
        if n == 1:
            parts = [{"owned_total": num(r["dofs"]), "halo_total": 0.0}]
        for p in range(n):
            row = [1.0, parts[p]["owned_total"], parts[p]["halo_total"]]
            if p == 0:
                X0.append((row, num(r["dofs"])))
                Y0.append(mem[0])
            else:
                X.append(row)
                Y.append(mem[p])
        used.append(f"{r['label']} {r['series']} np{n}")
    if len(X) < 3:
        sys.exit("scaling_model.py: too few ranks with memory and a partition report to fit the memory model")
    base, b_own, b_halo = lstsq(X, Y)
    b2 = lstsq([x[:2] for x in X], Y)  # sensitivity: owned DoFs only
    rms2 = math.sqrt(sum((y - b2[0] - b2[1] * x[1]) ** 2 for x, y in zip(X, Y)) / len(Y))
    pred = lambda row: base + b_own * row[1] + b_halo * row[2]
    res = [y - pred(x) for x, y in zip(X, Y)]
    rms = math.sqrt(sum(e * e for e in res) / len(res))
    # rank 0: the extra over a rank with its owned/halo DoFs, per global DoF (fit through the origin)
    ex = [(y - pred(x), d) for (x, d), y in zip(X0, Y0)]
    g0 = max(0.0, sum(e * d for e, d in ex) / sum(d * d for _, d in ex))
    res0 = [e - g0 * d for e, d in ex]
    rms0 = math.sqrt(sum(e * e for e in res0) / len(res0))
    # rank 0's start-up transient (it builds the global mesh): the log line "mesh start-up ...: rank 0 peak
    # resident A MB (+B MB during the mesh set-up" of every run; peak = (A - B) + s_mesh * DoFs
    su = []
    for r in summary:
        d = os.path.join(a.results, r["label"], r["series"], "np" + r["ranks"], "log.txt")
        m = re.search(r"mesh start-up [^:]*: rank 0 peak resident ([\d.]+) MB \(\+([\d.]+) MB during the mesh set-up",
                      open(d, errors="replace").read()) if os.path.isfile(d) else None
        if m and num(r["dofs"]) > 0:
            su.append((float(m.group(1)) * 2**20, float(m.group(2)) * 2**20, num(r["dofs"])))
    s_mesh = sum(b * dd for _, b, dd in su) / sum(dd * dd for _, _, dd in su) if su else 0.0
    su_base = statistics.median(pk - b for pk, b, _ in su) if su else 0.0

    # 3. GMRES per Newton fit
    G, gy = [], []
    for r in runs:
        gpn = num(r["gmres_per_newton"])
        if gpn == gpn:
            G.append([1.0, math.log2(int(r["ranks"])), math.log2(num(r["dofs"]))])
            gy.append(math.log2(gpn))
    if len({round(x[2], 6) for x in G}) < 2:  # one mesh only: no DoF term
        c0, c1 = lstsq([x[:2] for x in G], gy)
        c2 = 0.0
        notes.append("GMRES fit: one mesh size only, no DoF term")
    else:
        c0, c1, c2 = lstsq(G, gy)
    gfun = lambda n, d: 2.0 ** (c0 + c1 * math.log2(n) + c2 * math.log2(d))
    gres = max(abs(2.0 ** y - gfun(2.0 ** x[1], 2.0 ** x[2])) / 2.0 ** y for x, y in zip(G, gy))
    gfit = [f"    {r['label']} {r['series']} np{r['ranks']}: {num(r['gmres_per_newton']):.2f} measured, "
            f"{gfun(int(r['ranks']), num(r['dofs'])):.2f} fitted" for r in runs]
    wk = [r for r in runs if r["mode"] == "weak"]
    if len(wk) >= 2:  # sensitivity: the weak series alone (about 9-11 k DoFs per rank), g = 2^d0 DoFs^d1
        d0, d1 = lstsq([[1.0, math.log2(num(r["dofs"]))] for r in wk],
                       [math.log2(num(r["gmres_per_newton"])) for r in wk])
    else:
        d0 = d1 = float("nan")
    newton = statistics.mean(num(r["newton_per_step"]) for r in runs)

    # 4. time base: hypre on 1-2 ranks, not oversubscribed, steps after the first; only runs during which no
    #    other job's lamina processes ran (summary.csv other_lamina, other_lamina_end), unless there are none
    cand = [r for r in summary if r["status"] == "0" and not r["time_flag"] and int(r["ranks"]) <= 2 and
            (r["label"] == "hypre" or (not a.config.startswith("default") and r["label"] == a.config))]
    quiet = [r for r in cand if r.get("other_lamina") == "0" and r.get("other_lamina_end", "0") in ("0", "")]
    if quiet:
        cand = quiet
    else:
        notes.append("time base: no 1-2 rank run without other jobs' lamina processes running; all used")
    cnw, cit, tb = [], [], []
    for r in cand:
        n = int(r["ranks"])
        case = case_of(r)
        parts = parts_of(a.partition_dir, case, n) if case and n > 1 else []
        own = max(p["owned_total"] for p in parts) if parts else num(r["dofs"]) / n
        d = os.path.join(a.results, r["label"], r["series"], "np" + r["ranks"])
        st = read_csv(os.path.join(d, "steps.csv"))[1:]
        if not st:
            continue
        nw = statistics.median(num(s["newton_iterations"]) for s in st)
        it = statistics.median(num(s["linear_iterations"]) for s in st)
        asm = statistics.median(num(s["assembly_seconds"]) + num(s["prec_setup_seconds"]) for s in st)
        gm = statistics.median(num(s["gmres_seconds"]) for s in st)
        wall = statistics.median(num(s["wall_seconds"]) for s in st)
        rest = wall - asm - gm  # io, history terms, norms: per Newton
        cnw.append((asm + max(rest, 0.0)) / nw / own)
        cit.append(gm / it / own)
        tb.append(f"{r['label']} {r['series']} np{n} (load {r.get('load1', '?')}, other jobs' lamina processes "
                  f"{r.get('other_lamina', '?')}/{r.get('other_lamina_end', '?')} at start/end): "
                  f"{wall:.2f} s/step, {nw:.0f} Newton, {it:.0f} GMRES, "
                  f"largest part {own:.0f} DoFs -> {1e6 * cnw[-1]:.2f} us/DoF per Newton, "
                  f"{1e6 * cit[-1]:.3f} us/DoF per GMRES iteration")
    if not cnw:
        sys.exit("scaling_model.py: no hypre run on 1-2 ranks for the time base")
    c_nw, c_it = statistics.median(cnw), statistics.median(cit)

    # 2. the targets
    table, prows = [], []
    for name, ref, nax in TARGETS:
        for n in TARGET_RANKS:
            parts = parts_of(a.partition_dir, f"r{ref}a{nax}", n)
            if len(parts) != n:
                notes.append(f"no partition report {a.partition_dir}/r{ref}a{nax}/partition_{n}.csv")
                continue
            dofs = sum(p["owned_total"] for p in parts)
            mems = [pred([1.0, p["owned_total"], p["halo_total"]]) for p in parts]
            mem2 = max(b2[0] + b2[1] * p["owned_total"] for p in parts)
            mems[0] = max(mems[0] + g0 * dofs, su_base + s_mesh * dofs)
            own = [p["owned_total"] for p in parts]
            halo = [p["halo_total"] for p in parts]
            hmax = max(parts, key=lambda p: p["halo_total"])
            nbr = max(p["neighbours"] for p in parts)
            gpn = gfun(n, dofs)
            gpn_weak = 2.0 ** (d0 + d1 * math.log2(dofs))
            vol_it = 8.0 * sum(W_FIELD[f] * hmax["halo_" + f] for f in FIELDS)  # bytes per GMRES it, max part
            t_it_comm = vol_it / a.beta + ROUNDS_PER_IT * nbr * a.alpha + ALLREDUCE_PER_IT * 2 * math.log2(n) * a.alpha
            t_nw_comm = 8.0 * W_NEWTON * hmax["halo_total"] / a.beta + ROUNDS_PER_NEWTON * nbr * a.alpha
            t_comp = newton * (c_nw * max(own) + gpn * c_it * max(own))
            t_comm = newton * (t_nw_comm + gpn * t_it_comm)
            total_halo = sum(halo)
            table.append({
                "case": name, "refinement": ref, "n_axial": nax, "dofs": int(dofs), "ranks": n,
                "owned_mean": dofs / n, "owned_max": max(own), "halo_max": max(halo),
                "halo_total": total_halo, "neighbours_max": int(nbr),
                "mem_rank0_mb": mems[0] / 2**20, "mem_max_other_mb": max(mems[1:]) / 2**20,
                "mem_mean_mb": sum(mems) / n / 2**20, "mem_sum_gb": sum(mems) / 2**30,
                "mem_max_owned_only_fit_mb": max(mem2, su_base + s_mesh * dofs) / 2**20,
                "gmres_per_newton": gpn, "gmres_per_newton_weak_fit": gpn_weak, "newton_per_step": newton,
                "matvec_halo_mb_total": 8.0 * total_halo / 2**20,
                "comm_mb_per_gmres_it_max_rank": vol_it / 2**20,
                "comm_gb_per_step_total": newton * (gpn * 8.0 * sum(W_FIELD[f] * sum(p["halo_" + f] for p in parts)
                                                                     for f in FIELDS)
                                                    + 8.0 * W_NEWTON * total_halo) / 2**30,
                "t_compute_s": t_comp, "t_comm_s": t_comm, "t_step_s": t_comp + t_comm,
                "t_step_weak_fit_s": newton * (c_nw * max(own) + t_nw_comm
                                               + gpn_weak * (c_it * max(own) + t_it_comm))})
            prows.append({"case": name, "nparts": n, "dofs": int(dofs), "owned_max": max(own),
                          "owned_min": min(own), "halo_max": max(halo), "halo_total": total_halo,
                          "neighbours_max": int(nbr),
                          **{"halo_" + f + "_at_max": hmax["halo_" + f] for f in FIELDS}})

    cols = list(table[0].keys()) if table else []
    os.makedirs(os.path.dirname(os.path.abspath(out_csv)), exist_ok=True)
    with open(out_csv, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for t in table:
            w.writerow([f"{t[c]:.6g}" if isinstance(t[c], float) else t[c] for c in cols])
    stem = out_csv[:-4] if out_csv.endswith(".csv") else out_csv
    if prows:
        with open(stem + "_partition.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(list(prows[0].keys()))
            for p in prows:
                w.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in p.values()])

    inputs = [
        f"configuration: {a.config} (" + ("auto: S and G by hypre beyond 2 ranks; its runs on > 2 ranks and the runs "
                                          "labelled hypre (1-2 ranks)" if a.config.startswith("default") else
                                          "its runs and those labelled hypre") + ")",
        f"memory fit over {len(X)} ranks >= 1 of {len(used)} runs ({'; '.join(used)}):",
        f"  mem = {base / 2**20:.1f} MB + {b_own:.0f} B per owned DoF + {b_halo:.0f} B per halo DoF "
        f"(rms residual {rms / 2**20:.1f} MB)",
        f"  sensitivity, owned DoFs only: mem = {b2[0] / 2**20:.1f} MB + {b2[1]:.0f} B per owned DoF (rms residual "
        f"{rms2 / 2**20:.1f} MB; column mem_max_owned_only_fit_mb, the largest rank with it)",
        f"  rank 0 extra: {g0:.1f} B per global DoF (rms residual {rms0 / 2**20:.1f} MB over {len(ex)} runs)",
        f"  rank 0 start-up (global mesh, the log's 'mesh start-up' line of {len(su)} runs): {su_base / 2**20:.1f} MB + "
        f"{s_mesh:.1f} B per global DoF; rank 0 = max(solve peak, start-up peak)",
        f"GMRES per Newton = {2 ** c0:.3f} ranks^{c1:.3f} DoFs^{c2:.3f} (least squares in log2) over {len(G)} runs "
        f"(max relative residual {100 * gres:.0f} %); Newton per step {newton:.2f}"] + gfit + [
        f"  sensitivity, the weak series alone: GMRES per Newton = {2 ** d0:.3f} DoFs^{d1:.3f} (columns "
        f"gmres_per_newton_weak_fit, t_step_weak_fit_s)",
        "time base (hypre S/G, steps after the first):"] + ["  " + t for t in tb] + [
        f"  c_nw = {1e6 * c_nw:.3f} us per owned DoF per Newton iteration, c_it = {1e6 * c_it:.4f} us per owned "
        f"DoF per GMRES iteration (medians)",
        f"network: alpha = {1e6 * a.alpha:.2f} us per message, beta = {a.beta / 1e9:.1f} GB/s per rank",
        f"exchanges per GMRES iteration (estimates): fine-level halo of each field x "
        + ", ".join(f"{f} {W_FIELD[f]:g}" for f in FIELDS)
        + f"; {ROUNDS_PER_IT:g} neighbour rounds; {ALLREDUCE_PER_IT:g} allreduces (2 log2 P alpha each)",
        f"per Newton iteration: {W_NEWTON:g} full-halo exchanges, {ROUNDS_PER_NEWTON:g} neighbour rounds",
        f"partitions: {os.path.relpath(a.partition_dir)}/r<R>a<A>/partition_<N>.csv.gz (lamina partition), condensed in "
        f"{os.path.basename(stem)}_partition.csv"] + notes
    with open(stem + "_inputs.txt", "w") as f:
        f.write("\n".join(inputs) + "\n")
    print("\n".join(inputs))
    print()
    hdr = (f"{'case':>6} {'ranks':>5} {'own max':>8} {'halo max':>8} {'nbr':>4} {'rank0 MB':>9} {'max MB':>8} "
           f"{'sum GB':>7} {'GMRES/N':>7} {'MB/it max':>9} {'GB/step':>8} {'t comp':>8} {'t comm':>8} {'t step':>8}")
    print(hdr)
    for t in table:
        print(f"{t['case']:>6} {t['ranks']:>5} {t['owned_max']:>8.0f} {t['halo_max']:>8.0f} {t['neighbours_max']:>4} "
              f"{t['mem_rank0_mb']:>9.0f} {t['mem_max_other_mb']:>8.0f} {t['mem_sum_gb']:>7.1f} "
              f"{t['gmres_per_newton']:>7.1f} {t['comm_mb_per_gmres_it_max_rank']:>9.2f} "
              f"{t['comm_gb_per_step_total']:>8.1f} {t['t_compute_s']:>8.3f} {t['t_comm_s']:>8.3f} "
              f"{t['t_step_s']:>8.3f}")
    print(f"wrote {out_csv}")
    for t in table:
        if t["case"] == "11.9M" and t["ranks"] == 1024:
            worst = max(t["mem_rank0_mb"], t["mem_max_other_mb"])
            print(f"target 11.9M DoFs on 1024 ranks: largest rank {worst:.0f} MB "
                  f"({'below' if worst < 2048 else 'ABOVE'} 2 GB), {t['t_step_s']:.2f} s per step (model)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
