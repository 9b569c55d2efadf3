// The setting of raydiant's POV-Ray comparison scenes (as ../../../shared/bench/scenes/whitted.pov):
// camera, two point lights, a checkered floor; each NAME.pov adds its shapes, each NAME.toml is
// the same scene in raydiant's format (x negated: POV-Ray is left-handed).

global_settings { assumed_gamma 1.0 max_trace_level 10 ambient_light rgb 1 }
camera {
  perspective
  location <0, 1.5, -6>
  look_at <0, 0.9, 0>
  right x * image_width / image_height
  angle 45
}
background { rgb <0.30, 0.50, 0.95> }
light_source { <-6, 5, 1> color rgb 1.0 }
light_source { <5, 5, -4> color rgb 0.25 }
plane {
  y, 0
  pigment { checker color rgb <0.9, 0.1, 0.1> color rgb <0.95, 0.85, 0.1> }
  finish { ambient 0.05 diffuse 0.9 }
}
#declare Mirror = finish { ambient 0.02 diffuse 0.25 specular 0.8 roughness 0.005 reflection 0.7 }
#declare Matte = finish { ambient 0.05 diffuse 0.8 specular 0.4 roughness 0.02 }
