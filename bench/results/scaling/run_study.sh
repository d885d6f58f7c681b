#!/usr/bin/env bash
# The scaling study of bench/results/scaling.md (2 time steps per run, data/tube.ini), in the order it was
# run: cheapest first so that the largest runs can be dropped. Every lamina invocation goes through the
# lock of bench/scaling.sh (/tmp/lamina-bench.lock), one run per acquisition.
set -u
src="$(cd "$(dirname "$0")/../../.." && pwd)"
cd "$src" || exit 2
export STEPS=2
S=bench/scaling.sh
exact=(-s facsi.structure_solver=cholesky_schur -s facsi.geometry_solver=cholesky_schur)
ml=(-s facsi.structure_solver=ml -s facsi.geometry_solver=ml)
hypre=(-s facsi.structure_solver=hypre -s facsi.geometry_solver=hypre) # what auto picks beyond 2 ranks
lock=${LAMINA_BENCH_LOCK:-/tmp/lamina-bench.lock}
pdir=/tmp/lamina-bench/partition
part() { # part NAME PARTS -s ...: the partition report (serial), also under the lock; NAME = r<refinement>a<n_axial>
  local name=$1 parts=$2
  shift 2
  rm -rf "$pdir/$name"
  mkdir -p "$pdir/$name" bench/results/scaling/partition
  flock "$lock" build/apps/lamina partition data/tube.ini --parts "$parts" "$@" -s "output.directory=$pdir/$name" \
    > bench/results/scaling/partition/$name.log 2>&1
  cp "$pdir/$name/partition_summary.csv" "bench/results/scaling/partition/${name}_summary.csv"
  # the per-part rows the model reads (part, owned_*, halo_*, neighbours), gzipped
  mkdir -p "bench/results/scaling/partition/$name"
  for f in "$pdir/$name"/partition_[0-9]*.csv; do
    cut -d, -f1,4-15,18 "$f" | gzip -9n > "bench/results/scaling/partition/$name/$(basename "$f").gz"
  done
}
phase=${1:-all}
if [ "$phase" = all ] || [ "$phase" = A ]; then
  LAMINA_LABEL=default LAMINA_RANKS="1 2 4 8 16" $S strong -s mesh.refinement=2
  LAMINA_LABEL=exact LAMINA_RANKS="1 2 4 8 16" $S strong -s mesh.refinement=2 "${exact[@]}"
  LAMINA_LABEL=ml LAMINA_RANKS="1 2 4 8 16" $S strong -s mesh.refinement=2 "${ml[@]}"
fi
if [ "$phase" = all ] || [ "$phase" = H ]; then # hypre on 1-2 ranks: the time base of the model
  LAMINA_LABEL=hypre LAMINA_RANKS="1 2" $S strong -s mesh.refinement=2 "${hypre[@]}"
  LAMINA_LABEL=hypre LAMINA_RANKS="2" $S strong -s mesh.refinement=3 "${hypre[@]}"
fi
if [ "$phase" = all ] || [ "$phase" = P ]; then
  part r2a10 2,4,8,16,32,64 -s mesh.refinement=2
  part r3a10 2,4,8,16,32,64 -s mesh.refinement=3
  part r4a16 64,256,1024,4096 -s mesh.refinement=4 -s mesh.n_axial=16    # 0.9 M DoFs
  part r11a11 64,256,1024,4096 -s mesh.refinement=11 -s mesh.n_axial=11  # 11.9 M DoFs
fi
if [ "$phase" = all ] || [ "$phase" = W ]; then # the partitions of the weak runs (for the memory fit)
  part r1a20 2 -s mesh.n_axial=20
  part r1a40 4 -s mesh.n_axial=40
  part r2a20 16 -s mesh.refinement=2 -s mesh.n_axial=20
  part r3a12 32 -s mesh.refinement=3 -s mesh.n_axial=12
  part r4a10 64 -s mesh.refinement=4 -s mesh.n_axial=10
fi
if [ "$phase" = all ] || [ "$phase" = B ]; then
  LAMINA_LABEL=default LAMINA_RANKS="2 8 16" $S strong -s mesh.refinement=3
  LAMINA_LABEL=exact LAMINA_RANKS="2 8 16" $S strong -s mesh.refinement=3 "${exact[@]}"
  LAMINA_LABEL=ml LAMINA_RANKS="16" $S strong -s mesh.refinement=3 "${ml[@]}"
fi
if [ "$phase" = all ] || [ "$phase" = C ]; then
  LAMINA_LABEL=default LAMINA_RANKS="1 2 4 8 16 32 64" $S weak
fi
if [ "$phase" = all ] || [ "$phase" = D ]; then
  LAMINA_LABEL=default LAMINA_RANKS="32 64" $S strong -s mesh.refinement=3
fi
if [ "$phase" = T ]; then # the 1-2 rank runs again (times), with LAMINA_WAIT_QUIET for jobs outside the lock
  LAMINA_LABEL=hypre LAMINA_RANKS="1 2" $S strong -s mesh.refinement=2 "${hypre[@]}"
  LAMINA_LABEL=hypre LAMINA_RANKS="2" $S strong -s mesh.refinement=3 "${hypre[@]}"
  LAMINA_LABEL=default LAMINA_RANKS="1 2" $S strong -s mesh.refinement=2
  LAMINA_LABEL=exact LAMINA_RANKS="1 2" $S strong -s mesh.refinement=2 "${exact[@]}"
  LAMINA_LABEL=ml LAMINA_RANKS="1 2" $S strong -s mesh.refinement=2 "${ml[@]}"
fi
if [ "$phase" = N ]; then # the default again after commit 5a1df0f (auto also for F^ and S_p: hypre beyond 2 ranks;
  #                         hypre S with one level of aggressive coarsening), > 2 ranks only
  LAMINA_LABEL=default-5a1df0f LAMINA_RANKS="4 8 16" $S strong -s mesh.refinement=2
  LAMINA_LABEL=default-5a1df0f LAMINA_RANKS="8 16" $S strong -s mesh.refinement=3
  LAMINA_LABEL=default-5a1df0f LAMINA_RANKS="8 16 32 64" $S weak
  LAMINA_LABEL=default-5a1df0f LAMINA_RANKS="32 64" $S strong -s mesh.refinement=3
fi
