// A vase and a goblet as surfaces of revolution (raydiant: sor.toml).
#version 3.7;
#include "common.inc"
sor { 8, <0.3, -0.3>, <0.35, 0.0>, <0.7, 0.5>, <0.85, 0.95>, <0.45, 1.6>, <0.35, 1.9>, <0.5, 2.1>, <0.6, 2.3>
  translate <0.9, 0, 1.4> pigment { color rgb <0.2, 0.35, 0.9> } finish { Matte } }
sor { 7, <0.5, -0.2>, <0.6, 0.0>, <0.1, 0.15>, <0.1, 0.6>, <0.55, 0.9>, <0.5, 1.4>, <0.4, 1.7>
  translate <-1.1, 0, -0.4> pigment { color rgb <0.75, 0.75, 0.8> } finish { Mirror } }
