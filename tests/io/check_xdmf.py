#!/usr/bin/python3
"""Read back what tests/io/test_io.c wrote, with h5py and meshio (Debian's python3-h5py,
python3-meshio, python3-numpy), and check it against the analytic fields the test evaluated.

usage: check_xdmf.py DIR:NRANKS [DIR:NRANKS ...]

Per output directory: cell type, node/cell counts, times, every field value, Tet10/Tri6 mid-edge
node positions (VTK order), positive tet volumes, dataset types and attributes, the restart
index (kept steps, new mesh file, interrupted step not listed). Across directories (1 vs 2
ranks): the same mesh and bit-identical field values, compared node by node through the
coordinates (the output numbering depends on the partition)."""
import os
import sys
import xml.etree.ElementTree as ET

import h5py
import meshio
import numpy as np

FAILS = []


def expect(cond, what):
    if not cond:
        FAILS.append(what)
        print("FAIL:", what)


# same formulas as test_io.c
def f_pressure(x, t):
    return t * (1.0 + x[:, 0] + 2.0 * x[:, 1] * x[:, 1] + 3.0 * x[:, 2] * x[:, 2] * x[:, 2])


def f_velocity(x, t):
    return np.stack([t * x[:, 0], x[:, 1] * x[:, 2] + t, x[:, 0] - 2.0 * x[:, 2] * t], axis=1)


def f_stress(x, t):
    s = np.empty((len(x), 9))
    for i in range(3):
        for j in range(3):
            s[:, 3 * i + j] = (i + 1) * x[:, 0] + (j + 1) * x[:, 1] * x[:, 2] + (t if i == j else 0.0)
    return s


def f_tag(x):
    r = lambda v: np.floor(4 * v + 0.5).astype(np.int64)
    return r(x[:, 0]) + 5 * r(x[:, 1]) + 25 * r(x[:, 2])


TET_EDGES = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]  # = VTK_QUADRATIC_TETRA
TRI_EDGES = [(0, 1), (1, 2), (0, 2)]  # = VTK_QUADRATIC_TRIANGLE

BLOCKS = {  # name: (meshio type, XDMF TopologyType, nodes, cells, times)
    "fluid": ("tetra10", "Tetrahedron_10", 75, 24, [0.5, 1.25]),
    "interface": ("triangle6", "Triangle_6", 35, 12, [0.5, 1.25]),
    "mesh": ("tetra", "Tetrahedron", 27, 48, [0.0]),
    "tiny": ("triangle", "Triangle", 4, 2, [0.5, 1.25]),  # all on rank 0, other ranks empty
}


def close(a, b, rtol=1e-13):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and np.all(np.abs(a - b) <= rtol * (1.0 + np.abs(b)))


def check_geometry(tag, ctype, pts, conn):
    nv = 4 if ctype.startswith("tetra") else 3
    edges = TET_EDGES if nv == 4 else TRI_EDGES
    if conn.shape[1] > nv:
        for e, (a, b) in enumerate(edges):
            mid = 0.5 * (pts[conn[:, a], :2] + pts[conn[:, b], :2])  # z of Tri6 is lifted
            expect(close(pts[conn[:, nv + e], :2], mid), f"{tag}: mid-edge node {nv + e} not on edge {a}{b}")
    if nv == 4:
        d = [pts[conn[:, i]] - pts[conn[:, 0]] for i in (1, 2, 3)]
        vol = np.einsum("ij,ij->i", d[0], np.cross(d[1], d[2])) / 6
        expect(np.all(vol > 0), f"{tag}: non-positive tet volume")
        expect(abs(vol.sum() - 1.0) < 1e-12, f"{tag}: tet volumes sum to {vol.sum()}, not 1")
    expect(len(np.unique(conn)) == len(pts), f"{tag}: not every node is used by a cell")
    expect(len(np.unique(np.round(pts, 12), axis=0)) == len(pts), f"{tag}: duplicate node coordinates")


def check_xml(tag, path, topo, ntimes):
    root = ET.parse(path).getroot()
    grids = root.findall("./Domain/Grid/Grid")
    expect(len(grids) == ntimes, f"{tag}: index lists {len(grids)} steps, expected {ntimes}")
    for g in grids:
        expect(g.find("Topology").get("TopologyType") == topo, f"{tag}: TopologyType != {topo}")


def check_h5(tag, d, name, k, t, nn, nc):
    with h5py.File(f"{d}/{name}_{k:06d}.h5", "r") as f:
        expect(f.attrs["time"] == t, f"{tag}: step attribute time {f.attrs['time']} != {t}")
        expect(f.attrs["nnodes"] == nn and f.attrs["ncells"] == nc, f"{tag}: step nnodes/ncells attributes")
        shapes = {"pressure": ((nn,), "f8"), "velocity": ((nn, 3), "f8"), "stress": ((nn, 9), "f8"),
                  "tag": ((nn,), "i4"), "parity": ((nc,), "i4"), "partition": ((nc,), "i4"),
                  "centroid_plus_t": ((nc, 3), "f8")}
        expect(sorted(f.keys()) == sorted(shapes), f"{tag}: datasets {sorted(f.keys())}")
        for key, (shape, dt) in shapes.items():
            if key in f:
                expect(f[key].shape == shape and f[key].dtype == np.dtype(dt), f"{tag}: {key} {f[key].shape} {f[key].dtype}")
                want = "Cell" if shape[0] == nc and key in ("parity", "partition", "centroid_plus_t") else "Node"
                c = f[key].attrs["center"]
                c = c.decode() if isinstance(c, bytes) else c
                expect(c == want, f"{tag}: {key} center {c}")


def check_block(d, nranks, name):
    mtype, topo, nn, nc, times = BLOCKS[name]
    tag = f"{d}/{name}"
    check_xml(tag, f"{d}/{name}.xdmf", topo, len(times))
    expect(not os.path.exists(f"{d}/{name}.xdmf.tmp"), f"{tag}: temporary index left behind")
    with h5py.File(f"{d}/{name}_mesh.h5", "r") as f:
        pts_h5, conn_h5 = f["coordinates"][()], f["connectivity"][()]
        expect(conn_h5.dtype == np.int64 and pts_h5.dtype == np.float64, f"{tag}: mesh dtypes")
    out = {"points": pts_h5, "conn": conn_h5, "steps": []}
    with meshio.xdmf.TimeSeriesReader(f"{d}/{name}.xdmf") as r:
        pts, cells = r.read_points_cells()
        expect(len(cells) == 1 and cells[0].type == mtype, f"{tag}: cells {[c.type for c in cells]}")
        conn = cells[0].data
        expect(pts.shape == (nn, 3), f"{tag}: points shape {pts.shape}, expected ({nn}, 3)")
        expect(conn.shape[0] == nc, f"{tag}: {conn.shape[0]} cells, expected {nc}")
        expect(np.array_equal(pts, pts_h5) and np.array_equal(conn, conn_h5), f"{tag}: meshio != h5py")
        check_geometry(tag, mtype, pts, conn)
        expect(r.num_steps == len(times), f"{tag}: {r.num_steps} steps")
        nv = 4 if mtype.startswith("tetra") else 3
        P = 1 if name == "tiny" else nranks
        owner = np.array([next(q for q in range(P) if q * nc // P <= c < (q + 1) * nc // P) for c in range(nc)])
        for k in range(min(r.num_steps, len(times))):
            t, pd, cd = r.read_data(k)
            expect(t == times[k], f"{tag}: step {k} time {t} != {times[k]}")
            expect(close(pd["pressure"], f_pressure(pts, t)), f"{tag}: pressure at t={t}")
            expect(close(pd["velocity"], f_velocity(pts, t)), f"{tag}: velocity at t={t}")
            expect(close(pd["stress"], f_stress(pts, t)), f"{tag}: stress at t={t}")
            expect(np.array_equal(pd["tag"], f_tag(pts)), f"{tag}: node tags")
            expect(np.array_equal(cd["parity"][0], np.arange(nc) % 2), f"{tag}: cell parity")
            expect(np.array_equal(cd["partition"][0], owner), f"{tag}: partition ids for {nranks} ranks")
            cen = pts[conn[:, :nv]].mean(axis=1) + t
            expect(close(cd["centroid_plus_t"][0], cen), f"{tag}: cell centroid field at t={t}")
            check_h5(tag, d, name, k, t, nn, nc)
            out["steps"].append((t, pd, cd))
    return out


def check_restart(d):
    tag = f"{d}/restart"
    root = ET.parse(f"{d}/restart.xdmf").getroot()
    grids = root.findall("./Domain/Grid/Grid")
    times = [float(g.find("Time").get("Value")) for g in grids]
    expect(times == [0.0, 1.0, 1.5], f"{tag}: times {times} (interrupted step must not be listed)")
    for k, g in enumerate(grids):
        mesh = g.find("Geometry/DataItem").text.split(":")[0]
        want_mesh = "restart_mesh.h5" if k < 2 else "restart_mesh.000002.h5"
        expect(mesh == want_mesh, f"{tag}: step {k} references {mesh}")
        names = sorted(a.get("Name") for a in g.findall("Attribute"))
        expect(names == (["f"] if k < 2 else ["f", "g"]), f"{tag}: step {k} fields {names}")
        with h5py.File(f"{d}/{mesh}", "r") as m, h5py.File(f"{d}/restart_{k:06d}.h5", "r") as s:
            x = m["coordinates"][()]
            expect(close(s["f"][()], times[k] + x[:, 0]), f"{tag}: f at step {k}")
            if "g" in s:
                expect(close(s["g"][()], np.full(len(x), 2 * times[k])), f"{tag}: g at step {k}")
    with meshio.xdmf.TimeSeriesReader(f"{d}/restart.xdmf") as r:
        r.read_points_cells()
        expect(r.num_steps == 3, f"{tag}: meshio sees {r.num_steps} steps")
        t, pd, _ = r.read_data(2)
        expect(t == 1.5 and "g" in pd, f"{tag}: meshio step 2")


def canonical(out):
    """Node key = coordinates; returns {key: node index} and per-cell tuples of keys."""
    keys = [tuple(p) for p in out["points"]]
    return keys, [tuple(keys[i] for i in c) for c in out["conn"]]


def compare_runs(name, a, b, da, db):
    tag = f"{name}: {da} vs {db}"
    ka, ca = canonical(a)
    kb, cb = canonical(b)
    expect(sorted(ka) == sorted(kb), f"{tag}: different node sets")
    expect(ca == cb, f"{tag}: different cells (vertex coordinates in cell order)")
    idx_b = {k: i for i, k in enumerate(kb)}
    perm = np.array([idx_b.get(k, 0) for k in ka])  # node i of a is node perm[i] of b
    for (ta, pa, cda), (tb, pb, cdb) in zip(a["steps"], b["steps"]):
        expect(ta == tb, f"{tag}: times {ta} {tb}")
        for f in pa:
            expect(np.array_equal(pa[f], pb[f][perm]), f"{tag}: node field {f} differs at t={ta}")
        for f in cda:
            if f != "partition":
                expect(np.array_equal(cda[f][0], cdb[f][0]), f"{tag}: cell field {f} differs at t={ta}")


def main():
    runs = []
    for arg in sys.argv[1:]:
        d, n = arg.rsplit(":", 1)
        res = {name: check_block(d, int(n), name) for name in BLOCKS}
        check_restart(d)
        runs.append((d, res))
    for (da, ra), (db, rb) in zip(runs, runs[1:]):
        for name in BLOCKS:
            compare_runs(name, ra[name], rb[name], da, db)
    print(f"{'FAILED' if FAILS else 'passed'}: {len(FAILS)} failure(s) in {[r[0] for r in runs]}")
    return 1 if FAILS else 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except (OSError, KeyError) as e:  # a missing file or dataset is a failure, not a crash
        print("FAIL:", type(e).__name__, e)
        sys.exit(1)
