#!/usr/bin/env bash
# Memory of `lamina run data/tube.ini` against its size (issue "Performance": memory per DoF and the largest
# tube that fits in the machine's memory on 2 ranks). For every refinement in LEVELS: one time step on RANKS
# ranks with the memory check off; from run.json the peak resident set (VmHWM) of the largest rank and of all
# ranks, from the log the DoFs, the set-up and step seconds. Then a least-squares line
#   peak_all(DoFs) = a + b DoFs
# over the levels (a: the fixed cost of MPI, Trilinos and the libraries; b: the bytes per DoF that the case
# adds) and the largest DoF count and refinement whose predicted peak stays within MEMORY_GIB.
# Results: bench/results/memory.md and memory.csv. Holds the lock /tmp/lamina-bench.lock per run.
#
#   bash bench/memory.sh                     # LEVELS="1 2 3 4", RANKS=2, MEMORY_GIB = physical memory
#   LEVELS="5" bash bench/memory.sh          # add a level (appends to memory.csv)
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD:-$src/build}"
out="${OUT:-$src/bench/results/memory_runs}"
levels="${LEVELS:-1 2 3 4}"
np="${RANKS:-2}"
mem_gib="${MEMORY_GIB:-$(awk '/MemTotal/ {printf "%.2f", $2 / 1048576}' /proc/meminfo)}"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
mkdir -p "$out"
csv="$src/bench/results/memory.csv"
[ -f "$csv" ] || echo "refinement,ranks,dofs,peak_max_mb,peak_sum_mb,bytes_per_dof,setup_s,step_s,load" > "$csv"
for lev in $levels; do
  dir="$out/r${lev}_np${np}"
  rm -rf "$dir"
  load=$(cut -d' ' -f1 /proc/loadavg)
  flock /tmp/lamina-bench.lock mpiexec --oversubscribe -n "$np" "$build/apps/lamina" run "$src/data/tube.ini" \
    -s mesh.refinement="$lev" -s time.end=5e-4 -s output.directory="$dir" -s output.every=1000 \
    -s mesh.memory_check=false -s checkpoint.every=0 > "$dir.log" 2>&1
  python3 - "$dir" "$lev" "$np" "$load" >> "$csv" <<'EOF'
import csv, json, re, sys
d, lev, np_, load = sys.argv[1:5]
j = json.load(open(d + "/run.json"))
log = open(d + ".log").read()
dofs = int(re.search(r"total (\d+)", log).group(1))
setup = float(re.search(r"set-up: ([0-9.]+) s", log).group(1))
step = float(list(csv.DictReader(open(d + "/steps.csv")))[0]["wall_seconds"])
mx, sm = j["peak_rss_bytes_max"], j["peak_rss_bytes_sum"]
print("%s,%s,%d,%.0f,%.0f,%.0f,%.2f,%.2f,%s" % (lev, np_, dofs, mx / 2**20, sm / 2**20, sm / dofs, setup, step, load))
EOF
  tail -1 "$csv"
done
python3 - "$csv" "$mem_gib" "$np" > "$src/bench/results/memory.md" <<'EOF'
import csv, sys
rows = [r for r in csv.DictReader(open(sys.argv[1])) if r["ranks"] == sys.argv[3]]
mem = float(sys.argv[2]) * 2**30
x = [float(r["dofs"]) for r in rows]
y = [float(r["peak_sum_mb"]) * 2**20 for r in rows]
rows.sort(key=lambda r: float(r["dofs"]))
x = [float(r["dofs"]) for r in rows]
y = [float(r["peak_sum_mb"]) * 2**20 for r in rows]
# the line through the two largest rows: the marginal bytes per DoF there (the Cholesky factors of S and G
# fill superlinearly, so a fit over all rows would under-predict large meshes)
b = (y[-1] - y[-2]) / (x[-1] - x[-2]) if len(x) > 1 else y[-1] / x[-1]
a = y[-1] - b * x[-1]
print("# Memory against size (`bench/memory.sh`)\n")
print("`lamina run data/tube.ini`, one time step, %s ranks, memory check off; peak resident set (VmHWM) from "
      "run.json. x86_64 AMD EPYC (2 cores, KVM), Debian 12.\n" % sys.argv[3])
print("| refinement | DoFs | peak, largest rank (MB) | peak, all ranks (MB) | bytes/DoF | set-up s | step s | load |")
print("|---|---|---|---|---|---|---|---|")
for r in rows:
    print("| %s | %s | %s | %s | %s | %s | %s | %s |" % (r["refinement"], r["dofs"], r["peak_max_mb"], r["peak_sum_mb"],
                                                      r["bytes_per_dof"], r["setup_s"], r["step_s"], r["load"]))
print("\nLine through the two largest rows: peak(all ranks) = %.0f MB + %.0f bytes x DoFs (the marginal cost of "
      "a DoF there; the Cholesky factors fill superlinearly, so this is optimistic beyond the rows)." % (a / 2**20, b))
if b > 0:
    nmax = (mem - a) / b
    print("With %.1f GiB that predicts at most %.3g DoFs; the tube's DoFs grow about as refinement^3 (the last "
          "row: %.0f DoFs at refinement %s), so refinement %.2f." % (mem / 2**30, nmax, x[-1], rows[-1]["refinement"],
                                                               float(rows[-1]["refinement"]) * (nmax / x[-1]) ** (1 / 3)))
EOF
cat "$src/bench/results/memory.md"
