#!/usr/bin/python3
"""Offline partitioning tests (tests/partition_offline.cmake; docs/parallel.md "Offline partitioning").

usage: check_offline.py LAMINA DATAFILE MODE [RANKS]
  equal RANKS   `lamina partition --parts RANKS --write DIR` then a run with mesh.type = partitioned equals the
                in-memory run on RANKS ranks: every steps.csv value except timings and the probe to 1e-12
                relative, identical Newton/GMRES counts, every checkpoint dataset to 1e-12 and the same mesh
                fingerprint; a checkpoint of the in-memory run restarts the partitioned run and vice versa
                (the restarted step equals the uninterrupted one to 1e-12)
  refuse        exit status 2 on every refusal, each naming what is wrong: a 2-part directory on 3 ranks (both
                counts and the command that re-partitions), a missing directory, a truncated part file, a part
                file of another mesh (by its size, and with the manifest's size patched by its fingerprint), a
                coordinate changed in place (checksum), a manifest that is not HDF5, a directory without
                manifest, --write with two part counts
  memory        rank 0's start-up memory (`lamina mesh` on 3 ranks, the "mesh start-up" line of fsi/case.c:
                VmHWM at the end of the mesh set-up minus VmRSS before it): with mesh.type = partitioned at
                most 2 x its part's bytes + 6 MB; the in-memory rank 0 (which builds the whole mesh) is printed
                and must exceed that bound, so the check would catch a rank that holds the global mesh
Each test uses a small tube (data/tube.ini with mesh.length = 1, n_axial = 2; memory: refinement 6, n_axial 4)
in its own directory."""
import csv
import os
import re
import shutil
import subprocess
import sys

import h5py
import numpy as np

LAMINA, DATA, MODE = sys.argv[1], sys.argv[2], sys.argv[3]
RANKS = int(sys.argv[4]) if len(sys.argv) > 4 else 2
DT = 5e-4
SMALL = ["-s", "mesh.length=1", "-s", "mesh.n_axial=2", "-s", "output.log_level=info", "-s", "checkpoint.every=1",
         "-s", "checkpoint.keep=10"]
fails = []


def expect(cond, msg):
    if not cond:
        fails.append(msg)
        print("FAIL:", msg)
    return cond


def mpi(ranks):
    return ["mpiexec", "--oversubscribe", "-n", str(ranks)]


def sh(cmd, check=True, timeout=120):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if check and p.returncode != 0:
        print(p.stdout[-3000:], p.stderr[-3000:])
        expect(False, "%s: exit status %d" % (" ".join(cmd), p.returncode))
    return p


def partition(parts, outdir, extra=(), check=True):
    return sh([LAMINA, "partition", DATA] + SMALL + ["--parts", str(parts), "--write", outdir] + list(extra), check)


def run(ranks, outdir, steps, extra=(), restart=None, check=True):
    cmd = mpi(ranks) + [LAMINA, "run", DATA] + SMALL + ["-s", "time.end=%.10g" % (steps * DT),
                                                        "-s", "output.directory=" + outdir] + list(extra)
    if restart:
        cmd += ["--restart", restart]
    return sh(cmd, check)


def partitioned(d):
    return ["-s", "mesh.type=partitioned", "-s", "mesh.file=" + d]


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def close(a, b, rtol=1e-12):
    a, b = float(a), float(b)
    return abs(a - b) <= rtol * max(abs(a), abs(b), 1e-300) or a == b


def compare_csv(a, b, what, skip=("seconds",)):
    ra, rb = rows(a), rows(b)
    expect(len(ra) == len(rb) and len(ra) > 0, "%s: %d vs %d rows" % (what, len(ra), len(rb)))
    n = 0
    for x, y in zip(ra, rb):
        for k in x:
            if any(s in k for s in skip):
                continue
            n += 1
            expect(close(x[k], y[k]), "%s: %s = %s vs %s" % (what, k, x[k], y[k]))
    print("%s: %d values equal to 1e-12" % (what, n))


def compare_checkpoints(a, b, what, rtol=1e-12):
    worst = 0.0
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        expect(int(fa.attrs["mesh_fingerprint"]) == int(fb.attrs["mesh_fingerprint"]),
               what + ": mesh fingerprints %x vs %x" % (int(fa.attrs["mesh_fingerprint"]), int(fb.attrs["mesh_fingerprint"])))
        names = sorted(k for k in fa.keys() if isinstance(fa[k], h5py.Dataset))
        expect(names == sorted(k for k in fb.keys() if isinstance(fb[k], h5py.Dataset)), what + ": dataset names differ")
        expect(len(names) >= 18, what + ": %d datasets, expected >= 18" % len(names))
        for k in names:
            x, y = fa[k][()], fb[k][()]
            mask = ~np.isnan(x)
            expect(np.array_equal(mask, ~np.isnan(y)), what + ": %s: different rows present" % k)
            scale = np.max(np.abs(x[mask])) if mask.any() else 0.0
            if scale == 0.0:
                expect(np.max(np.abs(y[mask]), initial=0.0) == 0.0, what + ": %s: zero vs nonzero" % k)
                continue
            rel = np.max(np.abs(x[mask] - y[mask])) / scale
            worst = max(worst, rel)
            expect(rel <= rtol, what + ": %s differs by %.3e relative (limit %.1e)" % (k, rel, rtol))
        for attr in ("step", "time"):
            expect(fa.attrs[attr] == fb.attrs[attr], what + ": attribute %s %s vs %s" % (attr, fa.attrs[attr], fb.attrs[attr]))
    print("%s: largest relative difference %.3e" % (what, worst))


def ckpt(d, step):
    return os.path.join(d, "checkpoint_%08d.h5" % step)


def mode_equal():
    base = "po_equal_np%d" % RANKS
    shutil.rmtree(base, ignore_errors=True)
    os.makedirs(base)
    mem, part, parts = os.path.join(base, "mem"), os.path.join(base, "part"), os.path.join(base, "parts")
    run(RANKS, mem, 3)
    p = partition(RANKS, parts)
    expect(os.path.isfile(os.path.join(parts, "manifest.h5")), "no manifest.h5 in " + parts)
    expect(len([f for f in os.listdir(parts) if f.startswith("part_")]) == RANKS, "not %d part files" % RANKS)
    print(p.stdout.strip().splitlines()[-2] if p.stdout.strip() else "")
    q = run(RANKS, part, 3, partitioned(parts))
    expect("mesh start-up (partitioned" in q.stdout, "no partitioned start-up line in the run's log")
    expect("WARN" not in q.stdout + q.stderr, "warnings in the partitioned run: " + (q.stdout + q.stderr)[-500:])
    if fails:
        return
    for f in ("steps.csv", "newton.csv", "probe_theta0.csv"):
        compare_csv(os.path.join(mem, f), os.path.join(part, f), "%s (np %d)" % (f, RANKS))
    for s in (1, 3):
        compare_checkpoints(ckpt(mem, s), ckpt(part, s), "checkpoint %d in memory vs partitioned (np %d)" % (s, RANKS))
    # restart across the two mesh sources: checkpoint 2 of one run continues as the other to step 3
    for src, dst, extra, what in ((mem, "x_part", partitioned(parts), "in-memory checkpoint -> partitioned run"),
                                  (part, "x_mem", [], "partitioned checkpoint -> in-memory run")):
        d = os.path.join(base, dst)
        shutil.copytree(src, d)
        r = run(RANKS, d, 3, extra, restart=os.path.join(d, "checkpoint_00000002.h5"))
        expect("restart from" in r.stdout, what + ": no restart line")
        expect("WARN" not in r.stdout + r.stderr, what + ": warnings: " + (r.stdout + r.stderr)[-600:])
        if not fails:
            compare_checkpoints(ckpt(mem, 3), ckpt(d, 3), what + " (np %d)" % RANKS)


def refused(p, what, *needles):
    out = p.stdout + p.stderr
    expect(p.returncode == 2, "%s: exit status %d, expected 2: %s" % (what, p.returncode, out[-800:]))
    for n in needles:
        expect(n in out, "%s: message lacks '%s': %s" % (what, n, out[-800:]))
    line = [l for l in out.splitlines() if "error:" in l]
    print("%s: exit %d: %s" % (what, p.returncode, line[0][:300] if line else out[-200:]))


def mode_refuse():
    base = "po_refuse"
    shutil.rmtree(base, ignore_errors=True)
    os.makedirs(base)
    parts = os.path.join(base, "parts2")
    partition(2, parts)
    partition(2, os.path.join(base, "other2"), ["-s", "mesh.n_axial=3"])
    out = os.path.join(base, "out")
    refused(run(3, out, 1, partitioned(parts), check=False), "2 parts on 3 ranks", "2 part(s)", "3 rank(s)",
            "lamina partition", "--parts 3", "mpiexec -n 2")
    refused(run(2, out, 1, partitioned(os.path.join(base, "nowhere")), check=False), "missing directory", "nowhere")
    # a truncated part file
    d = os.path.join(base, "truncated")
    shutil.copytree(parts, d)
    f = os.path.join(d, "part_000001.h5")
    with open(f, "r+b") as h:
        h.truncate(os.path.getsize(f) // 2)
    refused(run(2, out, 1, partitioned(d), check=False), "truncated part", "part_000001.h5")
    # a part of another partition (another mesh) under the same name
    d = os.path.join(base, "foreign")
    shutil.copytree(parts, d)
    shutil.copy(os.path.join(base, "other2", "part_000001.h5"), os.path.join(d, "part_000001.h5"))
    refused(run(2, out, 1, partitioned(d), check=False), "foreign part", "part_000001.h5")
    # the same with the manifest's size of it patched to match: the fingerprint and counts refuse it
    d = os.path.join(base, "foreign_sized")
    shutil.copytree(os.path.join(base, "foreign"), d)
    with h5py.File(os.path.join(d, "manifest.h5"), "r+") as m:
        b = m["part_bytes"][()]
        b[1] = os.path.getsize(os.path.join(d, "part_000001.h5"))
        m["part_bytes"][...] = b
    refused(run(2, out, 1, partitioned(d), check=False), "foreign part of the manifest's size", "part_000001.h5",
            "fingerprint")
    # one coordinate changed in place (same size, valid HDF5): the checksum refuses it
    d = os.path.join(base, "changed")
    shutil.copytree(parts, d)
    with h5py.File(os.path.join(d, "part_000000.h5"), "r+") as h:
        h["node_xyz"][0] = h["node_xyz"][0] + 1e-3
    refused(run(2, out, 1, partitioned(d), check=False), "changed coordinate", "part_000000.h5", "checksum")
    # a manifest that is not HDF5, and no manifest at all
    d = os.path.join(base, "garbage")
    shutil.copytree(parts, d)
    open(os.path.join(d, "manifest.h5"), "w").write("not hdf5\n")
    refused(run(2, out, 1, partitioned(d), check=False), "garbage manifest", "manifest.h5")
    d = os.path.join(base, "nomanifest")
    shutil.copytree(parts, d)
    os.remove(os.path.join(d, "manifest.h5"))
    refused(run(2, out, 1, partitioned(d), check=False), "no manifest", "manifest.h5")
    refused(sh([LAMINA, "partition", DATA] + SMALL + ["--parts", "2,3", "--write", os.path.join(base, "x")], False),
            "--write with two part counts", "--write")


STARTUP = re.compile(r"mesh start-up \((in memory|partitioned).*rank 0 peak resident ([0-9.]+) MB \(\+([0-9.]+) MB "
                     r"during the mesh set-up, its part ([0-9.]+) MB\); largest rank ([0-9.]+) MB, mean rank ([0-9.]+) MB")


def mode_memory():
    base = "po_memory"
    shutil.rmtree(base, ignore_errors=True)
    os.makedirs(base)
    big = ["-s", "mesh.refinement=6", "-s", "mesh.n_axial=4"]
    parts = os.path.join(base, "parts3")
    partition(3, parts, big)
    got = {}
    for kind, extra in (("in memory", []), ("partitioned", partitioned(parts))):
        p = sh(mpi(3) + [LAMINA, "mesh", DATA] + SMALL + big + extra +
               ["-s", "output.directory=" + os.path.join(base, kind.replace(" ", "_"))])
        m = STARTUP.search(p.stdout)
        if not expect(m and m.group(1) == kind, "%s: no start-up memory line: %s" % (kind, p.stdout[-600:])):
            return
        got[kind] = [float(m.group(i)) for i in range(2, 7)]
        print("%s: rank 0 peak %.1f MB, +%.1f MB during the mesh set-up, part %.2f MB; largest rank %.1f MB, mean %.1f MB"
              % ((kind,) + tuple(got[kind])))
    peak, grow, part = got["partitioned"][:3]
    bound = 2.0 * part + 6.0
    expect(part > 3.0, "rank 0's part is %.2f MB: too small for the check" % part)
    expect(grow <= bound, "partitioned: rank 0 grew by %.1f MB during the mesh set-up, above 2 x its part (%.2f MB) + "
           "6 MB = %.1f MB" % (grow, part, bound))
    expect(got["in memory"][1] > bound, "in memory: rank 0 grew by %.1f MB only, not above the partitioned bound %.1f MB: "
           "the check does not tell the two apart" % (got["in memory"][1], bound))
    print("rank 0 growth: partitioned %.1f MB <= bound %.1f MB (2 x part %.2f MB + 6); in memory %.1f MB"
          % (grow, bound, part, got["in memory"][1]))


{"equal": mode_equal, "refuse": mode_refuse, "memory": mode_memory}[MODE]()
print("FAILED: %d check(s)" % len(fails) if fails else "all checks passed")
sys.exit(1 if fails else 0)
