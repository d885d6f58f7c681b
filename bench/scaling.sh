#!/usr/bin/env bash
# Strong and weak scaling of `lamina run` (docs/hpc.md "Scaling") for any solver configuration. The same script
# runs on the development machine and on a cluster (inside an allocation: LAMINA_LAUNCH="srun -n {n}").
#
# usage: bench/scaling.sh [strong|weak|all] [CASE.ini] [-s section.key=value ...]
#   strong  the case as given (default data/tube.ini, with the -s options) on every rank count of LAMINA_RANKS
#   weak    the case with the mesh grown with the rank count P so that the DoFs per rank stay about those
#           of the first count: mesh.refinement r = floor(r0 P^(1/3)) (DoFs ~ r^3 n_axial), then
#           mesh.n_axial = round(n0 P (r0 / r)^3) for the rest; r0, n0 = the case's refinement and n_axial
#           (data/tube.ini: 1 and 10, 11,305 DoFs; P = 2: n_axial 20; P = 8: refinement 2, n_axial 10)
#   all     strong, then weak (default)
# The -s options are any configuration (solver, FaCSI sub-solvers, mesh, ...); they apply to every run.
# Every run covers the first STEPS time steps (time.end = STEPS time.dt), writes no intermediate XDMF
# (output.every = 10^6), and holds the lock file (flock, one run per acquisition) so benchmarks started by
# anyone on the machine do not overlap. With an mpiexec/mpirun launcher, a rank count above LAMINA_CORES gets
# `--oversubscribe` (iteration counts and memory stay exact; times are then meaningless and flagged so).
# Each rank runs under `/usr/bin/time -f %M` (its peak resident set, file mem.<rank>), unless LAMINA_MEM=0 or
# /usr/bin/time is missing.
#
# Environment (all optional):
#   LAMINA_LABEL      configuration label for the results (default: "default" without -s options other than
#                     mesh.*, else the other -s options joined, e.g. facsi.structure_solver=ml -> structure_solver-ml)
#   LAMINA_RANKS      rank counts, e.g. "1 2 4 8" (default: 1 2 4 ... below LAMINA_MAX_RANKS, then LAMINA_MAX_RANKS)
#   LAMINA_MAX_RANKS  default: nproc (on Slurm: SLURM_NTASKS)
#   LAMINA_CORES      cores available to one run (default: SLURM_NTASKS, else nproc); runs on more ranks are
#                     oversubscribed
#   LAMINA_LAUNCH     launcher, {n} = the rank count (default "mpiexec -n {n}"; Slurm: "srun -n {n} --cpu-bind=cores")
#   LAMINA            the program (default build/apps/lamina, built by scripts/build.sh when missing)
#   LAMINA_MEM        1 (default): per-rank peak memory with /usr/bin/time; 0: off
#   LAMINA_WAIT_QUIET seconds the lock holder waits for other lamina processes (jobs outside the lock) to end
#                     before a run starts (default 0); file load records what was running at start and end
#   STEPS             time steps per run (default 3)
#   LAMINA_BENCH_OUT  results (default bench/results/scaling)
#   LAMINA_BENCH_WORK run directories (default /tmp/lamina-bench/scaling)
#   LAMINA_BENCH_LOCK lock file (default /tmp/lamina-bench.lock)
#   PYTHON            python with matplotlib for the plot (default /usr/bin/python3 if present, else python3)
#
# Results in LAMINA_BENCH_OUT: <label>/<series>/np<N>/ for every run, where <series> is strong-r<R>-a<A>
# (the refinement and n_axial of the strong runs) or weak-r<r0>-a<n0> (those of the weak base case); each run
# directory has steps.csv, timings.csv, newton.csv, run.json, run.ini (when lamina wrote them), log.txt,
# mem.<rank> (peak kB), status, wall_seconds, load (load averages and the number of lamina processes of others
# running at the start) and meta (label, mode, refinement, n_axial, ranks, cores,
# oversubscribed, options). A run replaces only its own np<N>/ directory. Then scripts/plot_scaling.py
# writes summary.csv (one row per run of every label and series: counts, memory per rank, seconds per step),
# <label>/<series>.csv (speed-up and efficiency per phase), and the plots scaling_gmres.png and
# scaling_memory.png (GMRES per Newton and per-rank peak memory against the rank count).
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"

mode=all
case "${1:-}" in strong|weak|all) mode=$1; shift ;; esac
case_ini="$src/data/tube.ini"
if [ $# -gt 0 ] && [ "${1#-}" = "$1" ]; then
  case_ini=$1
  shift
fi
user_sets=("$@")
[ -r "$case_ini" ] || { echo "scaling.sh: cannot read the case '$case_ini'" >&2; exit 2; }
case_ini="$(cd "$(dirname "$case_ini")" && pwd)/$(basename "$case_ini")"

steps=${STEPS:-3}
out=${LAMINA_BENCH_OUT:-$src/bench/results/scaling}
work=${LAMINA_BENCH_WORK:-/tmp/lamina-bench/scaling}
lock=${LAMINA_BENCH_LOCK:-/tmp/lamina-bench.lock}
launch=${LAMINA_LAUNCH:-"mpiexec -n {n}"}
maxr=${LAMINA_MAX_RANKS:-${SLURM_NTASKS:-$(nproc)}}
cores=${LAMINA_CORES:-${SLURM_NTASKS:-$(nproc)}}
if [ -z "${PYTHON:-}" ]; then
  if [ -x /usr/bin/python3 ]; then PYTHON=/usr/bin/python3; else PYTHON=python3; fi
fi
if [ -z "${LAMINA_RANKS:-}" ]; then
  LAMINA_RANKS=""
  for ((r = 1; r < maxr; r *= 2)); do LAMINA_RANKS+="$r "; done
  LAMINA_RANKS+="$maxr"
fi
if [ -z "${LAMINA:-}" ]; then
  LAMINA="$src/build/apps/lamina"
  [ -x "$LAMINA" ] || bash "$src/scripts/build.sh" >/dev/null
fi
if [ "$(id -u)" = 0 ]; then # Open MPI refuses root without these
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
if command -v flock >/dev/null 2>&1; then
  locked=(flock "$lock")
else
  echo "scaling.sh: flock not found: runs are not serialised against other benchmarks" >&2
  locked=()
fi
memwrap=()
if [ "${LAMINA_MEM:-1}" != 0 ]; then
  if [ -x /usr/bin/time ]; then
    # every rank under /usr/bin/time: its peak resident set in kB to DIR/mem.<rank> (Open MPI, PMI, Slurm)
    # shellcheck disable=SC2016
    memwrap=(sh -c 'd=$1; shift; exec /usr/bin/time -f %M -o "$d/mem.${OMPI_COMM_WORLD_RANK:-${PMI_RANK:-${SLURM_PROCID:-0}}}" "$@"' memwrap)
  else
    echo "scaling.sh: /usr/bin/time not found: no per-rank memory" >&2
  fi
fi

# The value of key in [section] of the case file, or of a -s section.key=value override (the last wins).
case_value() {
  local section=$1 key=$2 def=$3 v prev="" a
  v=$(awk -F= -v s="[$section]" -v k="$key" '/^[ \t]*\[/ { sec = $0; gsub(/[ \t]/, "", sec) }
        sec == s { kk = $1; gsub(/[ \t]/, "", kk); if (kk == k) { vv = $2; sub(/[;#].*/, "", vv); gsub(/[ \t]/, "", vv); val = vv } }
        END { print val }' "$case_ini")
  for a in "${user_sets[@]}"; do
    if [ "$prev" = -s ]; then
      case $a in "$section.$key="*) v=${a#*=} ;; esac
    fi
    prev=$a
  done
  echo "${v:-$def}"
}

# the configuration label: LAMINA_LABEL, else the -s options other than mesh.*, time.*, output.* joined
if [ -n "${LAMINA_LABEL:-}" ]; then
  label=$LAMINA_LABEL
else
  label="" prev=""
  for a in "${user_sets[@]}"; do
    if [ "$prev" = -s ]; then
      case $a in mesh.*|time.*|output.*) ;; *) k=${a%%=*}; label+="${label:+_}${k##*.}-${a#*=}" ;; esac
    fi
    prev=$a
  done
  label=${label:-default}
fi
label=$(printf '%s' "$label" | tr -c 'A-Za-z0-9._+-' '_')
opts="${user_sets[*]}"

dt=$(case_value time dt 5e-4)
tend=$(awk -v n="$steps" -v dt="$dt" 'BEGIN { printf "%.12g", n * dt }')
r0=$(case_value mesh refinement 1)
n0=$(case_value mesh n_axial 10)

failed=0
# run SERIES MODE N REFINEMENT N_AXIAL [-s ...]: one run of the case on N ranks; its files go to
# $out/$label/SERIES/npN/.
run() {
  local series=$1 m=$2 n=$3 rr=$4 na=$5
  shift 5
  local rdir="$work/$label/$series/np$n" keep="$out/$label/$series/np$n" cmd rc t0 t1 over=0
  rm -rf "$rdir" "$keep"
  mkdir -p "$rdir" "$keep"
  read -r -a cmd <<< "${launch//\{n\}/$n}"
  if [ "$n" -gt "$cores" ]; then
    over=1
    case $(basename "${cmd[0]}") in
      mpiexec|mpirun|orterun) cmd=("${cmd[0]}" --oversubscribe "${cmd[@]:1}") ;;
    esac
  fi
  [ ${#memwrap[@]} -gt 0 ] && cmd+=("${memwrap[@]}" "$keep")
  cmd+=("$LAMINA" run "$case_ini" "${user_sets[@]}" "$@" -s "output.directory=$rdir" -s output.every=1000000
        -s "time.end=$tend")
  {
    echo "label=$label"; echo "mode=$m"; echo "series=$series"; echo "refinement=$rr"; echo "n_axial=$na"
    echo "ranks=$n"; echo "cores=$cores"; echo "oversubscribed=$over"; echo "steps=$steps"; echo "options=$opts $*"
    echo "case=$case_ini"
  } > "$keep/meta"
  echo "$label $series, $n rank(s)$([ $over = 1 ] && echo ", oversubscribed"): ${cmd[*]}"
  set +e
  # one run per acquisition of the lock; the clock starts once the lock is held
  # (file load: /proc/loadavg (1, 5, 15 min, running/all tasks) and foreign=<lamina processes running> when the
  # run starts, foreign_end=<the same> when it ends; with LAMINA_WAIT_QUIET=S the lock holder first waits up
  # to S seconds for them to end)
  "${locked[@]}" sh -c 'w=0; while [ "$w" -lt "${LAMINA_WAIT_QUIET:-0}" ] && ps -eo comm | grep -q "^lamina$"; do
      sleep 2; w=$((w + 2)); done
    echo "$(cut -d" " -f1-4 /proc/loadavg) foreign=$(ps -eo comm | grep -c "^lamina$") waited=$w" > "$0/load"
    date +%s.%N > "$0/t0"; "$@"; rc=$?; date +%s.%N > "$0/t1"
    echo "foreign_end=$(ps -eo comm | grep -c "^lamina$")" >> "$0/load"; exit $rc' "$keep" "${cmd[@]}" \
    > "$keep/log.txt" 2>&1
  rc=$?
  set -e
  t0=$(cat "$keep/t0" 2>/dev/null || echo 0) t1=$(cat "$keep/t1" 2>/dev/null || echo 0)
  rm -f "$keep/t0" "$keep/t1"
  for f in steps.csv timings.csv newton.csv run.json run.ini; do
    [ -f "$rdir/$f" ] && cp "$rdir/$f" "$keep/"
  done
  echo "$rc" > "$keep/status"
  awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f\n", b - a }' > "$keep/wall_seconds"
  if [ "$rc" != 0 ]; then
    echo "  failed with status $rc: $(tail -1 "$keep/log.txt")" >&2
    failed=1
  else
    echo "  $(cat "$keep/wall_seconds") s"
  fi
  rm -rf "$rdir" # the run directory (HDF5 output) is not kept
}

if [ "$mode" = strong ] || [ "$mode" = all ]; then
  for n in $LAMINA_RANKS; do run "strong-r$r0-a$n0" strong "$n" "$r0" "$n0"; done
fi
if [ "$mode" = weak ] || [ "$mode" = all ]; then
  for n in $LAMINA_RANKS; do
    read -r r na < <(awk -v p="$n" -v r0="$r0" -v n0="$n0" 'BEGIN {
      r = int(r0 * p ^ (1 / 3) + 1e-9); if (r < 1) r = 1
      na = int(n0 * p * (r0 / r) ^ 3 + 0.5); if (na < 1) na = 1
      print r, na }')
    run "weak-r$r0-a$n0" weak "$n" "$r" "$na" -s "mesh.refinement=$r" -s "mesh.n_axial=$na"
  done
fi

# the summary CSVs and the plots (the summary needs no matplotlib; the plots are skipped without it)
"$PYTHON" "$src/scripts/plot_scaling.py" "$out" || failed=1
exit "$failed"
