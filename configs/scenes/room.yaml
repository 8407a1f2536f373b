# A 4 m x 3 m x 2.5 m room (the paper's "room" scene): red wall at x = 0, blue
# wall at x = 4, green floor, white walls and ceiling, a blue sphere, lit by a
# 1 m square area light under the ceiling, and seen through a 1 m x 0.8 m
# window in the wall y = 0. The window patch's normal points out of the room
# (-y); light leaving the room through it is what a camera outside would see.
name: room
materials:
  - {name: light, kind: emitter, luminance: [1000, 1000, 1000]}
  - {name: white, kind: diffuse, albedo: [0.8, 0.8, 0.8]}
  - {name: red, kind: diffuse, albedo: [0.7, 0.1, 0.1]}
  - {name: blue, kind: diffuse, albedo: [0.1, 0.15, 0.7]}
  - {name: green, kind: diffuse, albedo: [0.1, 0.6, 0.15]}
  - {name: blue_ball, kind: glossy, reflectance: [0.15, 0.2, 0.8], exponent: 20}
objects:
  - {type: rectangle, name: floor, material: green, center: [2, 1.5, 0], normal: [0, 0, 1], tangent: [1, 0, 0], size: [4, 3]}
  - {type: rectangle, name: ceiling, material: white, center: [2, 1.5, 2.5], normal: [0, 0, -1], tangent: [1, 0, 0], size: [4, 3]}
  - {type: rectangle, name: red_wall, material: red, center: [0, 1.5, 1.25], normal: [1, 0, 0], tangent: [0, 1, 0], size: [3, 2.5]}
  - {type: rectangle, name: blue_wall, material: blue, center: [4, 1.5, 1.25], normal: [-1, 0, 0], tangent: [0, 1, 0], size: [3, 2.5]}
  - {type: rectangle, name: back_wall, material: white, center: [2, 3, 1.25], normal: [0, -1, 0], tangent: [1, 0, 0], size: [4, 2.5]}
  # The window wall y = 0, around a window x in [1.5, 2.5], z in [0.9, 1.7].
  - {type: rectangle, name: sill, material: white, center: [2, 0, 0.45], normal: [0, 1, 0], tangent: [1, 0, 0], size: [4, 0.9]}
  - {type: rectangle, name: lintel, material: white, center: [2, 0, 2.1], normal: [0, 1, 0], tangent: [1, 0, 0], size: [4, 0.8]}
  - {type: rectangle, name: jamb_left, material: white, center: [0.75, 0, 1.3], normal: [0, 1, 0], tangent: [1, 0, 0], size: [1.5, 0.8]}
  - {type: rectangle, name: jamb_right, material: white, center: [3.25, 0, 1.3], normal: [0, 1, 0], tangent: [1, 0, 0], size: [1.5, 0.8]}
  - {type: sphere, name: ball, material: blue_ball, center: [2.6, 1.9, 0.5], radius: 0.5}
  - {type: rectangle, name: area_light, material: light, center: [2, 1.5, 2.49], normal: [0, 0, -1], tangent: [1, 0, 0], size: [1, 1]}
patches:
  # B = N x T = (-y) x x = +z.
  - {name: window, origin: [1.5, 0, 0.9], tangent: [1, 0, 0], normal: [0, -1, 0], width: 1.0, height: 0.8}
