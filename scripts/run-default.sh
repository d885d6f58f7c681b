#!/usr/bin/env bash
# The README's main command: install dependencies, build, and run the default pressure-wave case
# (data/tube.ini, paper section 4.1) at the coarse default resolution on 2 MPI ranks.
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
bash "$src/scripts/install-deps.sh"
bash "$src/scripts/build.sh"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
ranks="${LAMINA_RANKS:-2}"
cd "$src"
mpiexec -n "$ranks" "$src/build/apps/lamina" ${LAMINA_COMMAND:-run} data/tube.ini "$@"
