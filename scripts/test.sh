#!/usr/bin/env bash
# The test command of the README and of CI: install dependencies, build (Release, -Werror), run every
# ctest test (1- and 2-rank), then rebuild the serial unit tests with AddressSanitizer + UBSan and run them.
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
bash "$src/scripts/install-deps.sh"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
jobs="${LAMINA_JOBS:-$(nproc)}"
bash "$src/scripts/build.sh"
(cd "$src/build" && ctest --output-on-failure -j "$jobs" --timeout 600)

# Serial unit tests under AddressSanitizer + UndefinedBehaviorSanitizer (label "serial").
asan="$src/build-asan"
cmake -S "$src" -B "$asan" -DCMAKE_BUILD_TYPE=Debug -DLAMINA_SANITIZE=ON >/dev/null
cmake --build "$asan" -j "$jobs" --target lamina_serial_tests
(cd "$asan" && ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
   ctest --output-on-failure -j "$jobs" -L serial)
