#!/usr/bin/env bash
# expect_fail.sh PATTERN CMD...: CMD must exit non-zero (and not be killed by a signal or a
# timeout) and its stderr+stdout must match the extended regular expression PATTERN.
set -u
pattern="$1"; shift
out=$(timeout 120 "$@" 2>&1)
rc=$?
if [ $rc -eq 0 ]; then echo "FAIL: exit status 0 (expected failure) from: $*"; echo "$out"; exit 1; fi
if [ $rc -ge 124 ]; then echo "FAIL: exit status $rc (timeout or signal: ranks did not stop together?)"; echo "$out"; exit 1; fi
if ! grep -Eq -- "$pattern" <<<"$out"; then echo "FAIL: output does not match /$pattern/:"; echo "$out"; exit 1; fi
echo "ok: exit $rc, message matches /$pattern/"
echo "$out" | head -5
