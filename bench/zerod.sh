#!/usr/bin/env bash
# 0D outlets against a pressure outlet (issue "Cardiovascular boundary conditions"; docs/facsi.md "0D outlets"):
# data/tube.ini (20 steps, BDF1 then BDF2) on RANKS ranks with its pressure outlet, then with a resistance, an RCR and
# a coronary outlet, each with the Woodbury correction of FaCSI's fluid solve ([facsi] outlet_correction = true, the
# default) and without it. Per case: Newton iterations per step (mean, max), GMRES iterations per Newton iteration and
# the median wall time of a step (from steps.csv). The runs alternate A/B per kind and each holds the lock
# /tmp/lamina-bench.lock; with other jobs on the machine the times are only good for same-hour pairs.
# Results: bench/results/zerod.md.
#
#   bash bench/zerod.sh            # RANKS=1
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD:-$src/build}"
out="${OUT:-/tmp/lamina_zerod_bench}"
np="${RANKS:-1}"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
mkdir -p "$out"
declare -A KIND=(
  [pressure]=""
  [resistance]="-s boundary.outlet.condition=resistance -s boundary.outlet.r=1e4"
  [rcr]="-s boundary.outlet.condition=rcr -s boundary.outlet.rp=1000 -s boundary.outlet.c=1e-4 -s boundary.outlet.rd=1e4"
  [rcr_stiff]="-s boundary.outlet.condition=rcr -s boundary.outlet.rp=1e4 -s boundary.outlet.c=1e-5 -s boundary.outlet.rd=1e5"
  [coronary]="-s boundary.outlet.condition=coronary -s boundary.outlet.ra=1000 -s boundary.outlet.ram=2000 -s boundary.outlet.rv=1000 -s boundary.outlet.ca=2e-5 -s boundary.outlet.cim=1e-4 -s boundary.outlet.waveform=sine2 -s boundary.outlet.amplitude=5000 -s boundary.outlet.duration=0.01"
)
res="$src/bench/results/zerod.md"
{
  echo "# 0D outlets on data/tube.ini ($np rank(s), 20 steps; bench/zerod.sh)"
  echo
  echo "Machine: $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo); $(date -u +%F)."
  echo "Parameters (dyne s/cm^5, cm^5/dyne): resistance R 1e4; rcr Rp 1e3 C 1e-4 Rd 1e4; rcr_stiff Rp 1e4 C 1e-5 Rd 1e5;"
  echo "coronary Ra 1e3 Ca 2e-5 Ram 2e3 Cim 1e-4 Rv 1e3, Pim a sine2 pulse of 5000 dyne/cm^2 over 10 ms."
  echo
  echo "| outlet | outlet_correction | Newton/step (mean, max) | GMRES/Newton | median step [s] | load |"
  echo "|---|---|---|---|---|---|"
} > "$res"
for kind in pressure resistance rcr rcr_stiff coronary; do
  for corr in true false; do
    [ "$kind" = pressure ] && [ "$corr" = false ] && continue
    dir="$out/${kind}_$corr"
    rm -rf "$dir"
    load=$(cut -d' ' -f1 /proc/loadavg)
    # shellcheck disable=SC2086 # the settings are words
    flock /tmp/lamina-bench.lock mpiexec --oversubscribe -n "$np" "$build/apps/lamina" run "$src/data/tube.ini" \
      -s output.directory="$dir" -s output.every=1000 -s checkpoint.every=0 -s facsi.outlet_correction="$corr" \
      ${KIND[$kind]} > "$dir.log" 2>&1
    python3 - "$dir/steps.csv" "$kind" "$corr" "$load" >> "$res" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
newton = [int(r["newton_iterations"]) for r in rows]
gmres = sum(int(r["linear_iterations"]) for r in rows)
wall = statistics.median(float(r["wall_seconds"]) for r in rows)
print("| %s | %s | %.2f, %d | %.2f | %.3f | %s |" % (sys.argv[2], sys.argv[3] if sys.argv[2] != "pressure" else "-",
      sum(newton) / len(newton), max(newton), gmres / sum(newton), wall, sys.argv[4]))
PY
  done
done
cat "$res"
