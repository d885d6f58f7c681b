#!/usr/bin/env bash
# Backflow stabilisation defaults (issue 19 item 3, bench/results/backflow.md): every candidate of
# CANDIDATES on
#   (a) the Gmsh tube of tests/mesh/cylinder.geo (length 1) with tests/robust/cylinder.ini, meshed with
#       Mesh.CharacteristicLengthMax = 0.1 (the file's own), 0.12 and 0.09, on 1 and 2 ranks (RANKS): does
#       it run the 20 steps to time.end = 0.01 s, else the step that failed; Newton and GMRES iterations;
#   (b) data/tube.ini (1 rank, its own 20 steps): the largest difference of the probes (probe_theta0.csv:
#       u_r, u_theta, u_z, v_r) and of the steps.csv columns Q_inlet, p_inlet, Q_outlet, p_outlet, dp
#       against the reference, in % of that column's peak |value|; Newton and GMRES iterations.
# The reference is the former default, no stabilisation: [inlet]/[outlet] backflow = 0 and backflow_gradient
# = 0 (given explicitly, so the reference does not move with the default). A candidate is a name and its -s overrides; the name
# `default` has none (whatever the build's default is). CYL_INI: the Gmsh tube's data file; it must not set
# the backflow keys itself for `default` to mean the defaults (tests/robust/cylinder.ini sets backflow = 1
# on both sections: the -s overrides of the other candidates replace them).
#
#   bash bench/backflow_default.sh                        # all candidates below, RANKS="2 1"
#   CANDIDATES="default" RANKS=2 bash bench/backflow_default.sh
# Output: $OUT/summary.csv (one row per run) and the run directories; times are not part of the result
# (the machine is shared; nothing here runs under the bench lock).
set -uo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
lamina="${LAMINA:-$src/build/apps/lamina}"
out="${OUT:-$src/bench/out/backflow}"
ranks="${RANKS:-2 1}"
sizes="${SIZES:-0.1 0.12 0.09}"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
mkdir -p "$out"

# name|overrides (applied to every open section: inlet and outlet). NOGRAD: the surface-gradient
# regularisation off (its default c = 0.01 since bench/results/backflow.md), so that the reference and the
# earlier candidates mean what they measured
NOGRAD="-s boundary.inlet.backflow_gradient=0 -s boundary.outlet.backflow_gradient=0"
declare -A CAND=(
  [off]="-s inlet.backflow=0 -s outlet.backflow=0 $NOGRAD"
  [default]=""
  [inertial_b1]="-s inlet.backflow=1 -s outlet.backflow=1 -s boundary.inlet.backflow_form=inertial -s boundary.outlet.backflow_form=inertial $NOGRAD"
  [inertial_b0.2]="-s inlet.backflow=0.2 -s outlet.backflow=0.2 -s boundary.inlet.backflow_form=inertial -s boundary.outlet.backflow_form=inertial $NOGRAD"
  [inertial_outlet_b1]="-s inlet.backflow=0 -s outlet.backflow=1 -s boundary.outlet.backflow_form=inertial $NOGRAD"
  [total_pressure]="-s inlet.backflow=0 -s outlet.backflow=0 -s inlet.kind=total_pressure -s outlet.kind=total_pressure $NOGRAD"
  [inertial_b0.1]="-s inlet.backflow=0.1 -s outlet.backflow=0.1 -s boundary.inlet.backflow_form=inertial -s boundary.outlet.backflow_form=inertial $NOGRAD"
  [tangential_b1]="-s inlet.backflow=1 -s outlet.backflow=1 -s boundary.inlet.backflow_form=tangential -s boundary.outlet.backflow_form=tangential $NOGRAD"
  [reversed_b1]="-s inlet.backflow=1 -s outlet.backflow=1 -s boundary.inlet.backflow_form=reversed -s boundary.outlet.backflow_form=reversed $NOGRAD"
)
# the surface-gradient regularisation [boundary NAME] backflow_gradient = c (fsi/backflow.h), alone
# (gradient_cC) or with the inertial term beta (gradient_cC_bB): any C, B given in the candidate's name
for c in ${CANDIDATES:-}; do
  if [[ $c =~ ^gradient_c([0-9.e-]+)(_b([0-9.]+))?$ ]]; then
    g="${BASH_REMATCH[1]}" beta="${BASH_REMATCH[3]:-0}"
    CAND[$c]="-s inlet.backflow=$beta -s outlet.backflow=$beta -s boundary.inlet.backflow_form=inertial -s boundary.outlet.backflow_form=inertial -s boundary.inlet.backflow_gradient=$g -s boundary.outlet.backflow_gradient=$g"
  fi
done
candidates="${CANDIDATES:-off inertial_b1 inertial_b0.2 inertial_b0.1 inertial_outlet_b1 total_pressure tangential_b1 reversed_b1}"

# the three meshings
for h in $sizes; do
  msh="$out/cylinder_h$h.msh"
  [ -f "$msh" ] && continue
  sed "s/^Mesh.CharacteristicLengthMax = .*;/Mesh.CharacteristicLengthMax = $h;/" "$src/tests/mesh/cylinder.geo" > "$out/cylinder_h$h.geo"
  gmsh -3 -format msh41 "$out/cylinder_h$h.geo" -o "$msh" > "$out/gmsh_h$h.log" 2>&1 || { echo "gmsh failed for h = $h"; exit 1; }
done

summary="$out/summary.csv"
[ -f "$summary" ] || echo "candidate,case,ranks,exit,steps,failed_step,newton,gmres,max_diff_pct,worst_column" > "$summary"

# row CAND CASE NP DIR EXIT [REFDIR]: one summary row from DIR/steps.csv (and the log DIR.log)
row() {
  python3 - "$@" >> "$summary" <<'EOF'
import csv, os, re, sys
cand, case, np_, d, rc = sys.argv[1:6]
ref = sys.argv[6] if len(sys.argv) > 6 else ""
def rows(p):
    return list(csv.DictReader(open(p))) if os.path.exists(p) else []
s = rows(d + "/steps.csv")
log = open(d + ".log").read() if os.path.exists(d + ".log") else ""
m = re.search(r"step (\d+) \(t = [^)]*\) failed after", log)
failed = m.group(1) if m else ("" if rc == "0" else "?")
newton = sum(int(r["newton_iterations"]) for r in s)
gmres = sum(int(float(r["linear_iterations"])) for r in s)
diff, worst = "", ""
if ref and rc == "0":
    best = (-1.0, "")
    for name, cols in (("probe_theta0.csv", ("u_r", "u_theta", "u_z", "v_r")),
                       ("steps.csv", ("Q_inlet", "p_inlet", "Q_outlet", "p_outlet", "dp"))):
        a, b = rows(d + "/" + name), rows(ref + "/" + name)
        if len(a) != len(b):
            best = (float("inf"), name + " rows")
            continue
        for c in cols:
            peak = max(abs(float(r[c])) for r in b)
            dm = max(abs(float(x[c]) - float(y[c])) for x, y in zip(a, b))
            pct = 100.0 * dm / peak if peak > 0 else 0.0
            if pct > best[0]:
                best = (pct, c)
    diff, worst = "%.4g" % best[0], best[1]
print("%s,%s,%s,%s,%d,%s,%d,%d,%s,%s" % (cand, case, np_, rc, len(s), failed, newton, gmres, diff, worst))
EOF
}

ref="$out/tube_reference"
if [ ! -f "$ref/steps.csv" ]; then
  rm -rf "$ref"
  "$lamina" run "$src/data/tube.ini" -s output.directory="$ref" -s output.every=1000 ${CAND[off]} > "$ref.log" 2>&1
fi

for c in $candidates; do
  [ -n "${CAND[$c]+x}" ] || { echo "unknown candidate $c"; exit 2; }
  d="$out/tube_$c"
  rm -rf "$d"
  # shellcheck disable=SC2086
  "$lamina" run "$src/data/tube.ini" -s output.directory="$d" -s output.every=1000 ${CAND[$c]} > "$d.log" 2>&1
  row "$c" tube 1 "$d" $? "$ref"
  tail -n 1 "$summary"
  for h in $sizes; do
    for np in $ranks; do
      d="$out/gmsh_h${h}_np${np}_$c"
      rm -rf "$d"
      mpi=()
      [ "$np" -gt 1 ] && mpi=(mpiexec --oversubscribe -n "$np")
      # shellcheck disable=SC2086
      "${mpi[@]}" "$lamina" run "${CYL_INI:-$src/tests/robust/cylinder.ini}" -s output.directory="$d" \
        -s output.every=1000 -s mesh.file="$out/cylinder_h$h.msh" ${CAND[$c]} > "$d.log" 2>&1
      row "$c" "gmsh_h$h" "$np" "$d" $?
      tail -n 1 "$summary"
    done
  done
done
