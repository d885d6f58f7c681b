#!/usr/bin/env bash
# check_mesh_provenance.sh LAMINA DATAFILE NP: `lamina mesh` on NP ranks writes run.ini and run.json
# (status completed, exit status 0, mesh counts); run.ini is a valid data file that reproduces the same
# effective configuration (a second `lamina mesh run.ini` writes an identical run.ini apart from its
# "; source:" line); a failing mesh (missing .msh) leaves run.json with status failed, exit status 1
# and the cause; a usage error (unknown key) writes no provenance.
set -u
lamina="$1"; data="$2"; np="$3"
run() { timeout 120 mpiexec --oversubscribe -n "$np" "$@"; }
d1="prov_mesh_np$np"; d2="prov_mesh_np${np}_again"; d3="prov_mesh_np${np}_fail"; d4="prov_mesh_np${np}_usage"
rm -rf "$d1" "$d2" "$d3" "$d4"
fail() { echo "FAIL: $*"; exit 1; }
run "$lamina" mesh "$data" -s output.directory="$d1" -s mesh.n_axial=4 -s output.log_level=warn || fail "lamina mesh failed"
[ -f "$d1/run.ini" ] && [ -f "$d1/run.json" ] || fail "no run.ini/run.json in $d1"
/usr/bin/python3 - "$d1/run.json" "$np" <<'PY' || exit 1
import json, sys
d = json.load(open(sys.argv[1]))
np = int(sys.argv[2])
want = {"status": "completed", "exit_status": 0, "ranks": np}
bad = {k: d.get(k) for k, v in want.items() if d.get(k) != v}
m = d.get("mesh", {})
if bad or " mesh " not in d["command_line"] or not m.get("tets") or not m.get("p2_nodes") or m.get("parts") != np \
        or d.get("effective_config") != "run.ini" or not d.get("data_file", "").endswith(".ini"):
    sys.exit(f"FAIL: run.json: {bad} {d}")
print("ok: run.json", {k: d[k] for k in ("status", "exit_status", "ranks", "hosts", "git_commit")}, m)
PY
run "$lamina" mesh "$d1/run.ini" -s output.directory="$d2" -s output.log_level=warn || fail "lamina mesh $d1/run.ini failed"
diff <(grep -v '^; source:' "$d1/run.ini" | sed "s#$d1#DIR#") <(grep -v '^; source:' "$d2/run.ini" | sed "s#$d2#DIR#") \
  || fail "run.ini of the rerun differs"
# a Gmsh case without the tube keys of $data (they do not apply to a Gmsh mesh: refused, docs/mesh.md)
printf '[mesh]\ntype = gmsh\n' > "$d3.ini"
run "$lamina" mesh "$d3.ini" -s output.directory="$d3" -s mesh.file=nonexistent.msh >/dev/null 2>&1
rc=$?
[ "$rc" -eq 2 ] || fail "missing mesh: exit status $rc, expected 2 (an input error, docs/running.md)"
/usr/bin/python3 - "$d3/run.json" <<'PY' || exit 1
import json, sys
d = json.load(open(sys.argv[1]))
if d["status"] != "input error" or d["exit_status"] != 2 or "nonexistent.msh" not in d.get("error", "") or d["end_time"] is None:
    sys.exit(f"FAIL: failed run.json: {d}")
print("ok: failed run.json:", d["status"], d["exit_status"], d["error"])
PY
run "$lamina" mesh "$data" -s output.directory="$d4" -s mesh.colour=red >/dev/null 2>&1
rc=$?
[ "$rc" -eq 2 ] || fail "unknown key: exit status $rc, expected 2"
[ ! -e "$d4/run.json" ] || fail "a usage error wrote $d4/run.json"
echo "ok: lamina mesh provenance on $np rank(s)"
