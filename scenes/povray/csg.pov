// CSG: the classic tree (a cube rounded by a sphere, less three cylinders through it), a glass
// lens (two spheres' intersection), a bowl (a shell less the half-space above its rim) and a
// dumbbell (a union of two balls and a bar) (raydiant: csg.toml).
#version 3.7;
#include "common.inc"
difference {
  intersection {
    box { <-1, -1, -1>, <1, 1, 1> }
    sphere { <0, 0, 0>, 1.35 }
  }
  cylinder { <-2, 0, 0>, <2, 0, 0>, 0.55 }
  cylinder { <0, -2, 0>, <0, 2, 0>, 0.55 }
  cylinder { <0, 0, -2>, <0, 0, 2>, 0.55 }
  pigment { color rgb <0.9, 0.6, 0.2> } finish { Matte }
  scale 0.8
  rotate <0, 45, 0>
  translate <1.3, 0.8, 1.0>
}
intersection {
  sphere { <-1.3, 1.0, 0.4>, 1.2 }
  sphere { <-1.3, 1.0, -1.4>, 1.2 }
  pigment { color rgbf <1, 1, 1, 0.95> }
  finish { ambient 0 diffuse 0.05 specular 0.9 roughness 0.002 reflection 0.08 }
  interior { ior 1.5 }
}
difference {
  sphere { <0, 0.8, 2.8>, 0.8 }
  sphere { <0, 0.8, 2.8>, 0.7 }
  plane { -y, -0.8 }
  pigment { color rgb <0.75, 0.75, 0.8> } finish { Mirror }
}
union {
  sphere { <-0.6, 0.25, -2.2>, 0.25 }
  sphere { <0.6, 0.25, -2.2>, 0.25 }
  cylinder { <-0.6, 0.25, -2.2>, <0.6, 0.25, -2.2>, 0.1 }
  pigment { color rgb <0.2, 0.35, 0.9> } finish { Matte }
}
