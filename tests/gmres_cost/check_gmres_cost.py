#!/usr/bin/env python3
"""gmres_cost on a tiny tube (tests/gmres_cost.cmake): run bench/gmres_cost.c on 1 and 2 ranks with --reps 2
and check its output, not its timings:
  - the block table parses; the sum of the 12 block non-zeros equals la_mat_num_global_nonzeros of the
    assembled monolithic J (printed by the program from the matrix copied by solver_jacobian_monolithic);
  - block, J and FaCSI-matrix non-zero counts are identical on 1 and 2 ranks (global counts cannot depend on
    the partition; the Cholesky factors' nnz(L) can, through the gid order of the gathered matrix, and is
    not compared);
  - F^ has F's non-zeros and B^t^ has Bt's (facsi_update duplicates F and Bt and only changes row values);
  - every pass row names a source line found in the source tree (no NOT-FOUND), the default variant's
    passes (variant facsi: C1t and C1s_t never applied, the other ten blocks once, S and G by 2 triangular
    solves, 9 passes per level of the F^ hierarchy) and the CSV row parses with positive times, bounds and a
    bandwidth.
usage: check_gmres_cost.py MPIEXEC GMRES_COST TUBE_INI"""
import subprocess
import sys

TINY = ["mesh.n_circ=8", "mesh.n_axial=3", "mesh.n_radial_lumen=1", "mesh.n_radial_layer=1", "mesh.length=1.5",
        "time.scheme=bdf1", "output.log_level=warn"]
failures = []


def check(cond, msg):
    if not cond:
        failures.append(msg)
        print("FAIL:", msg)


def run(mpiexec, exe, ini, ranks):
    cmd = [mpiexec, "--oversubscribe", "-n", str(ranks), exe, ini, "--reps", "2", "--stream-mb", "8"]
    for s in TINY:
        cmd += ["-s", s]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    print(p.stdout)
    if p.returncode != 0:
        print(p.stderr)
        sys.exit(f"gmres_cost on {ranks} rank(s) failed with exit status {p.returncode}")
    return p.stdout


def section(out, title):
    """Rows (lists of cells) of the markdown table under the heading starting with title."""
    lines = out.splitlines()
    start = next(i for i, l in enumerate(lines) if l.startswith("## " + title))
    rows = []
    for l in lines[start + 1:]:
        if l.startswith("## "):
            break
        if l.startswith("|") and not l.startswith("|---"):
            rows.append([c.strip() for c in l.strip().strip("|").split("|")])
    return rows[1:]  # without the header


def parse(out):
    blocks = {r[0]: int(r[4]) for r in section(out, "Non-zeros")}
    passes = {r[0]: r for r in section(out, "Matrices of one FaCSI")}
    hdr = next(l for l in out.splitlines() if l.startswith("CSV_HEADER,")).split(",")[1:]
    row = next(l for l in out.splitlines() if l.startswith("CSV_ROW,")).split(",")[1:]
    return blocks, passes, dict(zip(hdr, row))


def check_one(ranks, blocks, passes, csv):
    names = ["F", "Bt", "B", "SDu", "SDp", "S", "G", "C1", "C1t", "C2", "C1s_t", "C3"]
    check(all(n in blocks for n in names), f"np{ranks}: the block table names the 12 blocks: {sorted(blocks)}")
    s = sum(blocks[n] for n in names if n in blocks)
    print(f"np{ranks}: sum of block nnz {s}, monolithic J nnz {blocks.get('monolithic J')}")
    check(s == blocks.get("sum of the blocks"), f"np{ranks}: printed sum {blocks.get('sum of the blocks')} != {s}")
    check(s == blocks.get("monolithic J"), f"np{ranks}: sum of block nnz {s} != monolithic J nnz {blocks.get('monolithic J')}")
    check(int(csv["nnz_J"]) == blocks.get("monolithic J") and int(csv["nnz_blocks"]) == s, f"np{ranks}: CSV nnz")
    check(all(blocks[n] > 0 for n in names), f"np{ranks}: every block has entries")
    for name, r in passes.items():
        check("NOT-FOUND" not in r[6], f"np{ranks}: pass row {name}: source line not found ({r[6]})")
    # default variant facsi (precond/facsi.c apply_facsi + fluid_lambda)
    for n in ["F", "Bt", "B", "SDu", "SDp", "C1", "C2", "C3"]:
        check(n in passes and float(passes[n][3]) == 1, f"np{ranks}: block {n} swept once per application")
    check("C1t" not in passes and "C1s_t" not in passes, f"np{ranks}: C1t, C1s_t are not applied by FaCSI")
    for n in ["S^-1", "G^-1"]:
        check(n in passes and float(passes[n][3]) == 2 and "CHOLMOD" in passes[n][5],
              f"np{ranks}: {n}: 2 triangular solves with the CHOLMOD factor")
    check(passes["F^^-1"][2] == str(blocks["F"]), f"np{ranks}: F^ nnz {passes['F^^-1'][2]} != F nnz {blocks['F']}")
    check(passes["B^t^ (coupled rows 0)"][2] == str(blocks["Bt"]), f"np{ranks}: B^t^ nnz != Bt nnz")
    check("ML" in passes["F^^-1"][5] and "OC" in passes["F^^-1"][5], f"np{ranks}: F^ by ML with its operator complexity")
    # ML NSSA, 1 V-cycle x 2 symmetric Gauss-Seidel sweeps: 2 x 2 pre + 2 x 2 post + 1 residual per level
    check(float(passes["F^^-1"][3]) == 9, f"np{ranks}: F^ hierarchy swept 9 times per level ({passes['F^^-1'][3]})")
    for k in ["bw_GBs", "a_s", "a_bound_s", "b_s", "b_bound_s", "c_s", "c_bound_s", "d_s", "d_bound_s"]:
        check(float(csv[k]) > 0, f"np{ranks}: CSV {k} = {csv[k]} > 0")
    check(int(csv["ranks"]) == ranks, f"np{ranks}: CSV ranks {csv['ranks']}")


def main():
    mpiexec, exe, ini = sys.argv[1:4]
    res = {}
    for ranks in (1, 2):
        res[ranks] = parse(run(mpiexec, exe, ini, ranks))
        check_one(ranks, *res[ranks])
    b1, p1, _ = res[1]
    b2, p2, _ = res[2]
    check(b1 == b2, f"block nnz differ between 1 and 2 ranks: {b1} vs {b2}")
    for n in p1:
        if "CHOLMOD" not in p1[n][5]:
            check(n in p2 and p1[n][1:3] == p2[n][1:3], f"pass row {n}: rows/nnz differ between 1 and 2 ranks")
    if failures:
        sys.exit(f"{len(failures)} check(s) failed")
    print("gmres_cost output checks passed")


main()
