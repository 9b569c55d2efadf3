// A height field from a 16-bit greyscale PNG (hills.png, 129 x 129, made for this comparison),
// flat triangles, beside a mirror sphere (raydiant: height_field.toml).
#version 3.7;
#include "common.inc"
height_field {
  png "hills.png"
  pigment { color rgb <0.35, 0.65, 0.3> } finish { Matte }
  scale <5, 1.2, 4>
  translate <-2.5, 0.01, -0.5>
}
sphere {
  <-1.6, 1.9, 2.6>, 0.7
  pigment { color rgb <0.75, 0.75, 0.8> } finish { Mirror }
}
