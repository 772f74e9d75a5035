// froth's layer rig (POV-Ray 3.7). Every object goes through Put, so one
// scene renders the beauty pass and each layer alone:
//   Layer 0 beauty, 1 liquid, 2 bubbles, 3 glass (and set), 9 id mask.
// In a layer pass the other layers' objects are `no_image`: invisible to
// camera rays, still casting shadows and seen in reflections and through
// refraction, so a layer pixel shows what is behind it as the beauty pass
// does. The id mask paints each object its layer's pure colour (liquid red,
// bubbles green, glass blue) with no lighting; render it without
// antialiasing (-A) so every pixel is one id.
#ifndef (Layer) #declare Layer = 0; #end

#macro Put(Obj, Id)
  #if (Layer = 0)
    object { Obj }
  #elseif (Layer = 9)
    object { Obj
      texture { pigment { rgb <(Id = 1), (Id = 2), (Id = 3)> }
                finish { ambient 0 diffuse 0 emission 1 } }
      interior { ior 1.0 } }
  #elseif (Layer = Id)
    object { Obj }
  #else
    object { Obj no_image }
  #end
#end
