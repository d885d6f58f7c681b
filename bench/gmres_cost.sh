#!/usr/bin/env bash
# Cost of one FaCSI-GMRES iteration (docs/facsi.md "Cost of one GMRES iteration"): bench/gmres_cost.c
# (target gmres_cost, built with the tests in $BUILD) on data/tube.ini at mesh.refinement 1, 2, 3 on 1 and 2
# ranks: block and FaCSI non-zeros, passes per FaCSI application, and the measured vs bandwidth-bound
# seconds of (a) J x, (b) P^-1 r, (c) the orthogonalisation, (d) their sum. Every run holds
# /tmp/lamina-bench.lock (the machine is shared); the 1-minute load is recorded before and after each run.
# Run it on a quiet machine: timings taken while other jobs run are worthless.
# Results: bench/results/gmres_cost.md (summary table + every run's full report) and gmres_cost.csv.
#   BUILD=dir (default <src>/build)  REPS=n (default 20)  LEVELS="1 2 3"  RANKS="1 2"  DEPTH=k (default 15)
#   OUT=dir (default <src>/bench/results; another directory for a trial run)
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD:-$src/build}"
reps="${REPS:-20}"
levels="${LEVELS:-1 2 3}"
ranks="${RANKS:-1 2}"
depth="${DEPTH:-15}"
outdir="${OUT:-$src/bench/results}"
mkdir -p "$outdir"
md="$outdir/gmres_cost.md"
csv="$outdir/gmres_cost.csv"
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j2 --target gmres_cost >/dev/null
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for r in $levels; do
  for n in $ranks; do
    out="$work/r${r}_np${n}.txt"
    echo "refinement $r, $n rank(s), before: $(cat /proc/loadavg)" >>"$work/loads"
    (cd "$src" && flock /tmp/lamina-bench.lock mpiexec --oversubscribe -n "$n" "$build/tests/gmres_cost" data/tube.ini \
      -s mesh.refinement="$r" -s output.log_level=warn --reps "$reps" --depth "$depth") >"$out" 2>"$work/r${r}_np${n}.err" ||
      { echo "gmres_cost failed at refinement $r on $n rank(s):"; cat "$work/r${r}_np${n}.err"; exit 1; }
    echo "refinement $r, $n rank(s), after:  $(cat /proc/loadavg)" >>"$work/loads"
  done
done
/usr/bin/python3 - "$work" "$md" "$csv" "$levels" "$ranks" <<'EOF'
import datetime, os, platform, subprocess, sys
work, md, csv, levels, ranks = sys.argv[1:6]
runs = [(r, n) for r in levels.split() for n in ranks.split()]
cpu = subprocess.run(["sh", "-c", "grep -m1 'model name' /proc/cpuinfo | cut -d: -f2"], capture_output=True,
                     text=True).stdout.strip()
header, rows, reports = None, [], []
for r, n in runs:
    text = open(os.path.join(work, f"r{r}_np{n}.txt")).read()
    reports.append((r, n, text))
    for line in text.splitlines():
        if line.startswith("CSV_HEADER,"):
            header = line.split(",")[1:]
        elif line.startswith("CSV_ROW,"):
            rows.append(line.split(",")[1:])
with open(csv, "w") as f:
    f.write(",".join(header) + "\n")
    for row in rows:
        f.write(",".join(row) + "\n")
cols = ["refinement", "ranks", "rows", "nnz_J", "bw_GBs", "J_MB", "a_s", "a_ratio", "a_mono_ratio", "b_s", "b_ratio",
        "c_s", "c_ratio", "d_s", "d_ratio"]
idx = [header.index(c) for c in cols]
with open(md, "w") as f:
    f.write("# Cost of one FaCSI-GMRES iteration\n\n")
    f.write(f"`bench/gmres_cost.sh`: `data/tube.ini` (first Newton correction of step 1), {platform.machine()}, {cpu}, "
            f"{datetime.date.today()}. Model and columns: docs/facsi.md \"Cost of one GMRES iteration\". "
            "`a` = J x by the block operator GMRES applies, `a_mono` = the same with the monolithic CSR copy, "
            "`b` = one FaCSI application, `c` = CGS2 orthogonalisation at the given depth, `d` = a + b + c; "
            "`*_s` median seconds (slowest rank), `*_ratio` = measured / bandwidth bound; `bw_GBs` = STREAM "
            "triad (sum over ranks, all at once); `J_MB` = bytes of one pass over J (compare with the cache "
            "size in each report: a working set that fits in cache can beat the memory bound).\n\n")
    f.write("| " + " | ".join(cols) + " |\n|" + "---|" * len(cols) + "\n")
    for row in rows:
        f.write("| " + " | ".join(row[i] for i in idx) + " |\n")
    f.write("\n## Load (/proc/loadavg before and after each run)\n\n```\n" + open(os.path.join(work, "loads")).read() + "```\n")
    for r, n, text in reports:
        body = "\n".join(l for l in text.splitlines() if not l.startswith("CSV_")).replace("\n# gmres_cost", "\n### gmres_cost")
        body = body.replace("\n## ", "\n#### ").replace("# gmres_cost", "### gmres_cost", 1)
        f.write(f"\n## Refinement {r}, {n} rank(s)\n\n{body}\n")
print(f"wrote {md} and {csv}")
EOF
