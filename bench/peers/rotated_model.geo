// The benchmark's rotated volume (rotated.geo) as a gmsh model for `sweepls
// sweep MODEL.msh` (the bench stage "model"): the same res x res transfinite
// source face turned by 90 degrees about the line x = -1, z = 0 through
// `layers` extrusion layers, but meshed on its boundary only (-2): the
// source, the structured sides, the target (a copy of the source); sweepls
// makes the res^2 * layers hexahedra.
//   gmsh rotated_model.geo -2 -format msh41 -o OUT.msh -setnumber res R -setnumber layers L
If (!Exists(res))
  res = 100;
EndIf
If (!Exists(layers))
  layers = 100;
EndIf

Point(1) = {0, 0, 0};
Point(2) = {1, 0, 0};
Point(3) = {1, 1, 0};
Point(4) = {0, 1, 0};
Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 1};
Curve Loop(1) = {1, 2, 3, 4};
Plane Surface(1) = {1};
Transfinite Curve {1, 2, 3, 4} = res + 1;
Transfinite Surface {1};
Recombine Surface {1};

out[] = Extrude {{0, 1, 0}, {-1, 0, 0}, -Pi/2} {
  Surface{1}; Layers{layers}; Recombine;
};
Physical Surface("source") = {1};
Physical Surface("target") = {out[0]};
Physical Surface("sides") = {out[2], out[3], out[4], out[5]};
Physical Volume("rotated") = {out[1]};
Mesh.MshFileVersion = 4.1;
