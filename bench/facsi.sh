#!/usr/bin/env bash
# Issue 4 benchmarks: FaCSI-GMRES on the pressure-wave tube (data/tube.ini).
#   levels   refinement 1, 2, 3 (the finest > 300,000 DoFs), 1 and 2 ranks
#   direct   the monolithic direct solve (UMFPACK/MUMPS) against FaCSI at refinement 1 (at refinement 2 one
#            direct step takes minutes and GBs: measured by hand, see bench/results/README.md)
#   hsweep   membrane thickness h = 0, 5, 10, 20, 40, 60, 80% of the 0.1 cm wall (H = 0.1 - h), 2 ranks
# Each run covers the first STEPS time steps (default 3). Results: bench/results/facsi_*.{csv,md}.
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
steps="${STEPS:-3}"
what="${1:-all}"
bash "$src/scripts/build.sh" >/dev/null
run() { /usr/bin/python3 "$src/bench/run_cases.py" "$@"; }
case "$what" in all|levels)
  run facsi_levels "$src/data/tube.ini" --steps "$steps" --set solver.type=facsi \
    --vary mesh.refinement=1,2,3 --ranks 1,2 ;;
esac
case "$what" in all|direct)
  run facsi_direct "$src/data/tube.ini" --steps "$steps" --vary solver.type=direct,facsi \
    --vary mesh.refinement=1 --ranks 1,2 ;;
esac
case "$what" in all|hsweep)
  run facsi_hsweep "$src/data/tube.ini" --steps "$steps" --set solver.type=facsi --ranks 2 \
    --zip membrane.thickness=0,0.005,0.01,0.02,0.04,0.06,0.08 \
    --zip mesh.wall_thickness=0.1,0.095,0.09,0.08,0.06,0.04,0.02 ;;
esac
