// Stenosed artery for Gmsh (docs/mesh.md "Stenosis with Gmsh"): the same kind of geometry as
// mesh.type = stenosis, with the region and surface names lamina knows (docs/registry.md):
// lumen "fluid" of radius R, healthy wall "wall0" of thickness H, and an eccentric plaque "atheroma":
// the part inside the lumen of an ellipsoid centred on the lumen surface at (0, R, L/2) with semi-axes
// (AX, AY, AZ), so it protrudes into the lumen by AY and its outer face lies on r = R (next to wall0).
// The test (tests/mesh/test_stenosis.c, gmsh) uses the same R, AX, AY, AZ: keep them in sync.
//   gmsh -3 -format msh41 stenosis.geo -o stenosis.msh
SetFactory("OpenCASCADE");
R = 0.18; H = 0.07; L = 2.0; eps = 1e-6;
AX = 0.15; AY = 0.15; AZ = 0.6;
Cylinder(1) = {0, 0, 0, 0, 0, L, R};
Cylinder(2) = {0, 0, 0, 0, 0, L, R + H};
Sphere(3) = {0, R, L / 2, 1};
Dilate {{0, R, L / 2}, {AX, AY, AZ}} { Volume{3}; }
// the plaque: the ellipsoid inside the lumen
BooleanIntersection(4) = { Volume{3}; Delete; }{ Volume{1}; };
// fragments: lumen minus plaque, plaque and wall annulus share their faces (conforming mesh)
BooleanFragments{ Volume{2}; Delete; }{ Volume{1, 4}; Delete; }

// Entities by bounding boxes (tags after the boolean operations are not predictable).
va() = Volume In BoundingBox{-AX - eps, R - AY - eps, L / 2 - AZ - eps, AX + eps, R + eps, L / 2 + AZ + eps};
vl() = Volume In BoundingBox{-R - eps, -R - eps, -eps, R + eps, R + eps, L + eps};
vf() = vl();
vf() -= va();
vw() = Volume{:};
vw() -= vl();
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
Physical Volume("wall0") = {vw()};
Physical Volume("atheroma") = {va()};
Physical Surface("inlet") = {s_in()};
Physical Surface("outlet") = {s_out()};
Physical Surface("wall_inlet") = {s_win()};
Physical Surface("wall_outlet") = {s_wout()};
Physical Surface("outer_wall") = {s_outer()};
// The fluid-solid interface (lumen wall and plaque surface) gets no physical group: lamina derives it.

Mesh.CharacteristicLengthMax = 0.06;
Mesh.CharacteristicLengthMin = 0.01;
Mesh.MeshSizeFromCurvature = 16; // elements per 2 pi of curvature: the plaque surface is resolved
