// A blob of five components, one of them taking away, and a second of two (raydiant: blob.toml).
#version 3.7;
#include "common.inc"
blob {
  threshold 0.5
  sphere { <0.9, 1.2, 1.6>, 1.0, 1.0 }
  sphere { <1.6, 1.4, 1.2>, 0.9, 1.0 }
  sphere { <0.4, 1.9, 1.4>, 0.8, 1.2 }
  sphere { <1.2, 0.5, 1.5>, 0.9, 1.0 }
  sphere { <1.1, 1.3, 1.0>, 0.5, -1.0 }
  pigment { color rgb <0.75, 0.75, 0.8> } finish { Mirror }
}
blob {
  threshold 0.4
  sphere { <-1.3, 0.7, -0.5>, 0.8, 1.0 }
  sphere { <-0.6, 0.6, -0.7>, 0.7, 1.0 }
  pigment { color rgb <0.2, 0.35, 0.9> } finish { Matte }
}
