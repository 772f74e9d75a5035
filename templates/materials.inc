// froth's materials (POV-Ray 3.7), one `M_<Name>` per `[render] materials`
// value. Liquids are clear dielectrics coloured by thickness (`fade_*`),
// the look of ink, oil and beer; bubbles are air (ior 1) inside the liquid,
// which gives their bright rims; glass is a closed shell of ior 1.5.

#declare F_Liquid = finish { specular 0.6 roughness 0.005 reflection { 0.02, 1 fresnel } conserve_energy }

#declare M_Water = material {
  texture { pigment { rgbf <1, 1, 1, 0.97> } finish { F_Liquid } }
  interior { ior 1.33 fade_distance 0.2 fade_power 1001 fade_color <0.8, 0.92, 1.0> }
}
#declare M_Ink = material {
  texture { pigment { rgbf <0.6, 0.7, 1, 0.9> } finish { F_Liquid } }
  interior { ior 1.34 fade_distance 0.01 fade_power 1001 fade_color <0.05, 0.1, 0.6> }
}
#declare M_Oil = material {
  texture { pigment { rgbf <1, 0.95, 0.7, 0.92> } finish { F_Liquid } }
  interior { ior 1.47 fade_distance 0.03 fade_power 1001 fade_color <0.9, 0.7, 0.2> }
}
#declare M_Ale = material {
  texture { pigment { rgbf <1, 0.85, 0.5, 0.95> } finish { F_Liquid } }
  interior { ior 1.34 fade_distance 0.03 fade_power 1001 fade_color <0.95, 0.55, 0.1> }
}
#declare M_Stout = material {
  texture { pigment { rgbf <0.3, 0.15, 0.08, 0.6> } finish { F_Liquid } }
  interior { ior 1.34 fade_distance 0.004 fade_power 1001 fade_color <0.15, 0.06, 0.02> }
}
#declare M_Glass = material {
  texture { pigment { rgbf <0.98, 1, 0.99, 0.98> }
            finish { specular 0.8 roughness 0.001 reflection { 0.04, 1 fresnel } conserve_energy } }
  interior { ior 1.5 }
}
#declare M_Bubble_Wet = material {
  texture { pigment { rgbf <1, 1, 1, 0.9> } finish { specular 0.4 roughness 0.01 reflection { 0.02, 1 fresnel } } }
  interior { ior 1.0 }
}
#declare M_Bubble_Dry = material {
  texture { pigment { rgbf <1, 0.98, 0.95, 0.6> } finish { diffuse 0.6 specular 0.3 roughness 0.02 } }
  interior { ior 1.0 }
}
#declare M_Matte = material {
  texture { pigment { rgb <0.8, 0.8, 0.8> } finish { diffuse 0.8 } }
}
