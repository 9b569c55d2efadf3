// Implicit surfaces: a surface of genus two and a superellipsoid (raydiant: isosurface.toml).
#version 3.7;
// max_gradient is set well above each function's largest gradient in its box, so that POV-Ray's
// root finder misses nothing.
#include "common.inc"
isosurface {
  function { pow(x*pow(x - 1, 2)*(x - 2) + y*y, 2) + z*z - 0.0144 }
  contained_by { box { <-0.3, -1.1, -0.5>, <2.3, 1.1, 0.5> } }
  open max_gradient 40 accuracy 0.00001
  translate <-1, 0, 0> rotate x*90 translate <0.5, 1.3, 1.5>
  pigment { color rgb <0.2, 0.35, 0.9> } finish { Matte }
}
isosurface {
  function { pow(abs(x), 6) + pow(abs(y), 6) + pow(abs(z), 6) - 1 }
  contained_by { box { -1.05, 1.05 } }
  open max_gradient 40 accuracy 0.00001
  scale 0.6 rotate y*30 translate <-1.1, 0.6, -0.5>
  pigment { color rgb <0.75, 0.75, 0.8> } finish { Mirror }
}
