// Tori: a mirror ring standing behind, a blue one lying in front (raydiant: torus.toml).
#version 3.7;
#include "common.inc"
torus { 1.1, 0.35 rotate x*90 translate <0.9, 1.45, 1.6> pigment { color rgb <0.75, 0.75, 0.8> } finish { Mirror } }
torus { 0.7, 0.25 translate <-1.0, 0.25, -0.6> pigment { color rgb <0.2, 0.35, 0.9> } finish { Matte } }
