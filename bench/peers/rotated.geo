// The benchmark's rotated volume (issue 5), the same one `sweepls gen rotated`
// makes: the unit square [0,1]^2 at z = 0, meshed as a res x res transfinite
// quad face, turned by 90 degrees about the line x = -1, z = 0 (direction +y)
// through `layers` element layers: res^2 * layers hexahedra (1 M by default).
// sweepls-bench runs
//   gmsh rotated.geo -3 -format msh41 -o OUT.msh -setnumber res R -setnumber layers L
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
// only the hexahedra are written (as sweepls writes only hexahedra)
Physical Volume("hex") = {out[1]};
Mesh.MshFileVersion = 4.1;
