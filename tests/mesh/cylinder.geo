// Small straight artery for the mesh_gmsh test (docs/mesh.md "Making a mesh with Gmsh"):
// lumen "fluid" of radius R inside a wall annulus "wall" of thickness H, axis z from 0 to L.
// The test (tests/mesh/test_mesh.c) uses the same R, H, L: keep them in sync.
SetFactory("OpenCASCADE");
R = 0.5; H = 0.1; L = 1.0; eps = 1e-6;
Cylinder(1) = {0, 0, 0, 0, 0, L, R};
Cylinder(2) = {0, 0, 0, 0, 0, L, R + H};
// Fragment so the lumen and the wall share the interface surface (conforming mesh).
BooleanFragments{ Volume{2}; Delete; }{ Volume{1}; Delete; }

// Entities are found by bounding boxes (tags after the boolean operation are not predictable).
vf() = Volume In BoundingBox{-R - eps, -R - eps, -eps, R + eps, R + eps, L + eps};
vw() = Volume{:};
vw() -= vf();
s_in() = Surface In BoundingBox{-R - eps, -R - eps, -eps, R + eps, R + eps, eps};
s_out() = Surface In BoundingBox{-R - eps, -R - eps, L - eps, R + eps, R + eps, L + eps};
s_inner() = Surface In BoundingBox{-R - eps, -R - eps, -eps, R + eps, R + eps, L + eps};
s_z0() = Surface In BoundingBox{-2 * R, -2 * R, -eps, 2 * R, 2 * R, eps};
s_zL() = Surface In BoundingBox{-2 * R, -2 * R, L - eps, 2 * R, 2 * R, L + eps};
s_win() = s_z0();
s_win() -= s_in();
s_wout() = s_zL();
s_wout() -= s_out();
s_outer() = Surface{:};
s_outer() -= s_inner();
s_outer() -= s_z0();
s_outer() -= s_zL();

Physical Volume("fluid") = {vf()};
Physical Volume("wall") = {vw()};
Physical Surface("inlet") = {s_in()};
Physical Surface("outlet") = {s_out()};
Physical Surface("wall_inlet") = {s_win()};
Physical Surface("wall_outlet") = {s_wout()};
Physical Surface("outer_wall") = {s_outer()};
// The interface (lumen lateral surface) gets no physical group: lamina derives it.

Mesh.CharacteristicLengthMax = 0.1;
