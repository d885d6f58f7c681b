#!/usr/bin/env bash
# Configure and build lamina (Release, -Wall -Wextra -Werror) into build/ (or $LAMINA_BUILD_DIR).
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
bdir="${LAMINA_BUILD_DIR:-$src/build}"
jobs="${LAMINA_JOBS:-$(nproc)}"
cmake -S "$src" -B "$bdir" -DCMAKE_BUILD_TYPE=Release -DLAMINA_WERROR=ON "$@" >/dev/null
cmake --build "$bdir" -j "$jobs"
