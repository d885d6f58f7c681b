#!/usr/bin/python3
"""Independent check of `lamina mesh` output (meshio + numpy): DIR NRANKS CASE.ini.

Reads DIR/mesh.xdmf and DIR/boundary.xdmf and checks, from the coordinates alone: every tet has positive
volume; the Tetrahedron_10 mid-edge nodes are the midpoints of the edges (0,1),(1,2),(0,2),(0,3),(1,3),(2,3);
the fluid and wall volumes of the tube of CASE.ini (radius, length, one wall layer, n_circ cells around) equal
those of the inscribed n_circ-gon prisms; region tags are {1 (fluid), 10 (wall0)}; partition ids cover 0..NRANKS-1; the boundary carries
every face tag 1..6 and the interface (tag 6) area equals that of the n_circ-gon cylinder."""
import configparser
import sys
import numpy as np
import meshio

d, nranks = sys.argv[1], int(sys.argv[2])
case = configparser.ConfigParser(inline_comment_prefixes=(";", "#"))
case.read(sys.argv[3])
mesh_keys = case["mesh"]
R, L = float(mesh_keys["radius"]), float(mesh_keys["length"])
H = float(mesh_keys["wall_thickness"])  # one wall layer
NC = int(mesh_keys["n_circ"]) * int(mesh_keys.get("refinement", "1"))
fails = []


def check(cond, msg):
    if not cond:
        fails.append(msg)


def read(path):
    with meshio.xdmf.TimeSeriesReader(path) as r:
        pts, cells = r.read_points_cells()
        t, pd, cd = r.read_data(0)
    return pts, cells, pd, cd


pts, cells, pd, cd = read(f"{d}/mesh.xdmf")
check(cells[0].type == "tetra10", f"cell type {cells[0].type}")
conn = cells[0].data
x = pts[conn]  # (ntet, 10, 3)
vol = np.einsum("ij,ij->i", np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]), x[:, 3] - x[:, 0]) / 6.0
check(vol.min() > 0, f"non-positive tet volume {vol.min()}")
edges = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]
mid_err = max(np.abs(x[:, 4 + e] - 0.5 * (x[:, a] + x[:, b])).max() for e, (a, b) in enumerate(edges))
check(mid_err < 1e-12, f"mid-edge nodes are not edge midpoints (error {mid_err})")
region = np.asarray(cd["region"][0]).ravel()
part = np.asarray(cd["partition"][0]).ravel()
check(set(np.unique(region)) == {1, 10}, f"regions {np.unique(region)}")
check(set(np.unique(part)) == set(range(nranks)), f"partitions {np.unique(part)}")
vf, vw = vol[region == 1].sum(), vol[region == 10].sum()
# the generator puts the NC boundary vertices of every circle exactly on it: the exact volumes are
# those of the inscribed NC-gon prisms (the curved cylinder is larger: 2.5% at NC = 16)
poly = 0.5 * NC * np.sin(2 * np.pi / NC)
ef, ew = poly * R * R * L, poly * ((R + H) ** 2 - R * R) * L
check(abs(vf - ef) / ef < 1e-9, f"fluid volume {vf} vs {ef}")
check(abs(vw - ew) / ew < 1e-9, f"wall volume {vw} vs {ew}")

bpts, bcells, bpd, bcd = read(f"{d}/boundary.xdmf")
check(bcells[0].type == "triangle6", f"boundary cell type {bcells[0].type}")
tag = np.asarray(bcd["tag"][0]).ravel()
check(set(np.unique(tag)) == {1, 2, 3, 4, 5, 6}, f"face tags {np.unique(tag)}")
y = bpts[bcells[0].data[tag == 6]]
area = 0.5 * np.linalg.norm(np.cross(y[:, 1] - y[:, 0], y[:, 2] - y[:, 0]), axis=1).sum()
ea = NC * 2 * R * np.sin(np.pi / NC) * L
check(abs(area - ea) / ea < 1e-9, f"interface area {area} vs {ea}")
r = np.hypot(y[:, :3, 0], y[:, :3, 1])
check(np.abs(r - R).max() < 1e-9, f"interface vertices off the lumen circle by {np.abs(r - R).max()}")

print(f"{d}: {len(conn)} tets, fluid volume {vf:.6f} (exact {ef:.6f}), wall volume {vw:.6f} (exact {ew:.6f}), "
      f"interface area {area:.6f}, mid-edge error {mid_err:.1e}")
if fails:
    print("FAIL:\n  " + "\n  ".join(fails))
    sys.exit(1)
print("passed")
