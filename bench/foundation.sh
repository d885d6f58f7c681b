#!/usr/bin/env bash
# Foundation benchmark (issue 2): P2 vector elasticity on the tube wall at refinement levels 1..LEVELS
# (default 5), on 1 and 2 ranks: DoFs, errors, assembly rate, ML set-up and solve times, GMRES iterations.
# Writes bench/results/foundation_np{1,2}.txt and prints the machine it ran on.
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
levels="${1:-5}"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
bash "$src/scripts/build.sh" >/dev/null
mkdir -p "$src/bench/results"
for np in 1 2; do
  out="$src/bench/results/foundation_np$np.txt"
  {
    echo "# $(date -u +%F) $(uname -m) $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $np rank(s)"
    mpiexec -n "$np" "$src/build/tests/test_mms" elasticity /dev/null "$levels"
  } | tee "$out"
done
