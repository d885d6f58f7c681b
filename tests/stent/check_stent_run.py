#!/usr/bin/python3
"""Check the interface cell field "stent" of a `lamina run` with [stent] enabled (tests/stent.cmake),
with h5py and numpy (Debian's python3-h5py, python3-numpy).

usage: check_stent_run.py DIR STEPS ZMIN ZMAX

The field must be listed in every step of DIR/interface.xdmf (STEPS + 1 grids with t = 0), hold one
value per interface triangle in [0, 1], be the same in every step (the pattern is fixed in the reference
configuration), be positive on some triangles and zero on every triangle whose vertices all lie outside
the stent's axial extent [ZMIN, ZMAX]."""
import os
import re
import sys

import h5py
import numpy as np

d, steps, zmin, zmax = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
fails = []


def expect(cond, what):
    if not cond:
        fails.append(what)
        print("FAIL:", what)


xdmf = open(os.path.join(d, "interface.xdmf")).read()
files = re.findall(r'Format="HDF">([^<:]+):/stent<', xdmf)
expect(len(files) == steps + 1, "%d steps list the field 'stent', expected %d" % (len(files), steps + 1))
with h5py.File(os.path.join(d, "interface_mesh.h5"), "r") as m:
    conn, xyz = np.array(m["connectivity"]), np.array(m["coordinates"])
vals = []
for f in files:
    with h5py.File(os.path.join(d, f), "r") as h:
        vals.append(np.array(h["stent"]))
for k, v in enumerate(vals):
    expect(v.shape == (len(conn),), "step %d: %s values for %d triangles" % (k, v.shape, len(conn)))
    expect(np.all(v >= 0) and np.all(v <= 1), "step %d: values outside [0, 1]" % k)
    expect(np.array_equal(v, vals[0]), "step %d: the field changed" % k)
v = vals[0]
z = xyz[conn[:, :3], 2]
outside = (z.max(axis=1) < zmin) | (z.min(axis=1) > zmax)
expect(np.count_nonzero(v) > 0, "no triangle on the stent")
expect(np.all(v[outside] == 0), "%d triangles outside [%g, %g] have a strut fraction" %
       (np.count_nonzero(v[outside]), zmin, zmax))
print("stent field: %d triangles, %d with struts, max fraction %.3f, %d outside the stent all zero" %
      (len(v), np.count_nonzero(v), v.max(), np.count_nonzero(outside)))
sys.exit(1 if fails else 0)
