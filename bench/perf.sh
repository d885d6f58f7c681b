#!/usr/bin/env bash
# Performance benchmark of `lamina run data/tube.ini` (issue "Performance"; results in bench/results/perf.md):
# for every refinement level and rank count, the previous defaults ("before": ML V-cycles for S and G, fixed
# GMRES tolerance, no extrapolation, no preconditioner reuse) and today's defaults ("after"). Per run: median
# seconds per step over the steps after the first (the first carries the one-time S/G set-up), Newton per
# step, GMRES per Newton step, set-up seconds (mesh + problem, from the log), max RSS per rank (GNU time) and
# bytes per DoF. Every run holds the lock /tmp/lamina-bench.lock, so timings never overlap other benchmarks.
#
#   bash bench/perf.sh                       # levels 1 2 3, ranks 1 2, both configurations
#   LEVELS="1 2" RANKS="2" CONFIGS=after STEPS="1:10 2:4 3:3" bash bench/perf.sh
# Environment: BUILD (default build/), OUT (bench/results/perf), LAUNCH (default "mpiexec --oversubscribe -n {n}").
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD:-$src/build}"
out="${OUT:-$src/bench/results/perf_runs}"
levels="${LEVELS:-1 2 3}"
ranks="${RANKS:-1 2}"
configs="${CONFIGS:-before after}"
steps_of="${STEPS:-1:10 2:4 3:3}"
launch="${LAUNCH:-mpiexec --oversubscribe -n {n}}"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
BEFORE=(-s facsi.structure_solver=ml -s facsi.geometry_solver=ml -s solver.eisenstat_walker=false
        -s newton.extrapolate=false -s facsi.reuse=false)
mkdir -p "$out"
csv="$out/perf.csv"
echo "config,refinement,ranks,dofs,steps,s_per_step,newton_per_step,gmres_per_newton,setup_s,max_rss_mb,bytes_per_dof,load" > "$csv"
nsteps() { for p in $steps_of; do [ "${p%%:*}" = "$1" ] && echo "${p#*:}" && return; done; echo 3; }
for lev in $levels; do
  n_steps=$(nsteps "$lev")
  for np in $ranks; do
    for cfg in $configs; do
      dir="$out/r${lev}_np${np}_${cfg}"
      rm -rf "$dir" "$dir.rss" # time -a appends: a stale .rss would double bytes/DoF
      extra=()
      [ "$cfg" = before ] && extra=("${BEFORE[@]}")
      cmd="${launch//\{n\}/$np}"
      load=$(cut -d' ' -f1 /proc/loadavg)
      # each rank under GNU time: one max-RSS line per rank in rss.txt
      flock /tmp/lamina-bench.lock $cmd /usr/bin/time -a -o "$dir.rss" -f "%M" "$build/apps/lamina" run "$src/data/tube.ini" \
        -s mesh.refinement="$lev" -s time.end="$(python3 -c "print($n_steps * 5e-4)")" -s output.directory="$dir" \
        -s output.every=1000 "${extra[@]}" > "$dir.log" 2>&1
      python3 - "$dir" "$cfg" "$lev" "$np" "$load" >> "$csv" <<'EOF'
import csv, re, statistics, sys
d, cfg, lev, np_, load = sys.argv[1:6]
rows = list(csv.DictReader(open(d + "/steps.csv")))
wall = [float(r["wall_seconds"]) for r in rows]
newton = sum(int(r["newton_iterations"]) for r in rows)
gm = sum(int(r["linear_iterations"]) for r in rows)
log = open(d + ".log").read()
dofs = int(re.search(r"total (\d+)", log).group(1))
setup = float(re.search(r"set-up: ([0-9.]+) s", log).group(1))
rss = [int(x) for x in open(d + ".rss").read().split()]
mb = max(rss) / 1024.0
print("%s,%s,%s,%d,%d,%.3f,%.2f,%.1f,%.2f,%.0f,%.0f,%s" % (cfg, lev, np_, dofs, len(rows),
      statistics.median(wall[1:] if len(wall) > 1 else wall), newton / len(rows), gm / max(1, newton), setup, mb,
      sum(rss) * 1024.0 / dofs, load))
EOF
      tail -1 "$csv"
    done
  done
done
python3 - "$csv" > "$out/perf.md" <<'EOF'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print("| refinement | ranks | DoFs | config | s/step | Newton/step | GMRES/Newton | set-up s | max RSS/rank MB | bytes/DoF | load |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    print("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (r["refinement"], r["ranks"], r["dofs"], r["config"],
          r["s_per_step"], r["newton_per_step"], r["gmres_per_newton"], r["setup_s"], r["max_rss_mb"], r["bytes_per_dof"], r["load"]))
EOF
echo "bench/perf.sh: $csv, $out/perf.md"
