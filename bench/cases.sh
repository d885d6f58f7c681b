#!/usr/bin/env bash
# Cost of the paper's section 4.2/4.3 cases at their default resolution (docs/cases.md, results in
# bench/results/cases.md): for every case file and rank count, STEPS time steps; per run the DoFs per field,
# median seconds per step over the steps after the first (the first carries the one-time S/G Cholesky
# set-up), Newton per step, GMRES per Newton step, the set-up time and the projected time of one 0.8 s cardiac
# cycle (0.8 / dt steps x the median). Every run holds /tmp/lamina-bench.lock (no overlapping timings).
#   bash bench/cases.sh                        # all five cases, 1 and 2 ranks, 4 steps
#   CASES="stenosis_case4 stented" RANKS=2 STEPS=6 bash bench/cases.sh
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD:-$src/build}"
out="${OUT:-$src/bench/results/cases_runs}"
cases="${CASES:-stenosis_case1 stenosis_case2 stenosis_case3 stenosis_case4 stented}"
ranks="${RANKS:-1 2}"
steps="${STEPS:-4}"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
mkdir -p "$out"
csv="$out/cases.csv"
echo "case,ranks,dofs_u,dofs_p,dofs_ds,dofs_lambda,dofs_df,dofs_total,steps,s_per_step,newton_per_step,gmres_per_newton,setup_s,cycle_hours,load" > "$csv"
for c in $cases; do
  for np in $ranks; do
    dir="$out/${c}_np$np"
    rm -rf "$dir"
    dt=$(awk -F= '/^\[time\]/{t=1} t && $1 ~ /^dt/ {gsub(/ /,"",$2); print $2; exit}' "$src/data/$c.ini")
    load=$(cut -d' ' -f1 /proc/loadavg)
    flock /tmp/lamina-bench.lock mpiexec -n "$np" "$build/apps/lamina" run "$src/data/$c.ini" \
      -s time.end="$(python3 -c "print($steps * $dt)")" -s output.directory="$dir" -s output.every=1000 \
      -s checkpoint.every=0 > "$dir.log" 2>&1
    python3 - "$dir" "$c" "$np" "$dt" "$load" >> "$csv" <<'PY'
import csv, re, statistics, sys
d, c, np_, dt, load = sys.argv[1:6]
rows = list(csv.DictReader(open(d + "/steps.csv")))
wall = [float(r["wall_seconds"]) for r in rows]
med = statistics.median(wall[1:] if len(wall) > 1 else wall)
newton = sum(int(r["newton_iterations"]) for r in rows)
gm = sum(int(r["linear_iterations"]) for r in rows)
log = open(d + ".log").read()
m = re.search(r"DoFs: u (\d+), p (\d+), d_s (\d+), lambda (\d+), d_f (\d+), total (\d+)", log)
setup = float(re.search(r"set-up: ([0-9.]+) s", log).group(1))
cycle_h = 0.8 / float(dt) * med / 3600
print(",".join([c, np_] + list(m.groups()) + [str(len(rows)), "%.3f" % med, "%.2f" % (newton / len(rows)),
                "%.1f" % (gm / newton), "%.2f" % setup, "%.2f" % cycle_h, load]))
PY
    tail -1 "$csv"
  done
done
python3 - "$csv" > "$out/cases.md" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print("| case | ranks | DoFs u / p / d_s / λ / d_f (total) | s/step | Newton/step | GMRES/Newton | set-up s | 1 cycle (h) | load |")
print("|---|---|---|---|---|---|---|---|---|")
for r in rows:
    print("| %s | %s | %s / %s / %s / %s / %s (%s) | %s | %s | %s | %s | %s | %s |" % (
        r["case"], r["ranks"], r["dofs_u"], r["dofs_p"], r["dofs_ds"], r["dofs_lambda"], r["dofs_df"], r["dofs_total"],
        r["s_per_step"], r["newton_per_step"], r["gmres_per_newton"], r["setup_s"], r["cycle_hours"], r["load"]))
PY
cat "$out/cases.md"
