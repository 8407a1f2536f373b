# A test scene with a dynamic range of 1e6: a dim emitting panel
# (1 cd/m^2) behind the lamp's opening patch and a small sphere of
# 1e6 cd/m^2 hanging between them.
name: dynamic_range
materials:
  - {name: dim, kind: emitter, luminance: [1, 1, 1]}
  - {name: bright, kind: emitter, luminance: [1000000, 1000000, 1000000]}
objects:
  - {type: rectangle, name: panel, material: dim, center: [0, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [40, 40]}
  - {type: sphere, name: bulb, material: bright, center: [0, 0, 0.03], radius: 0.02}
patches:
  - {name: opening, origin: [-0.3, 0.15, 0], tangent: [1, 0, 0], normal: [0, 0, -1], width: 0.6, height: 0.3}
