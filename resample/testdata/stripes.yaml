# Resample tests: a striped emitting plane 5 cm behind the opening, in 16
# strips 5 cm wide along x alternating 1000 and 250 cd/m^2 (and a dim
# panel beyond them): a scene whose depth is known, for the depth sweep.
name: stripes
materials:
  - {name: bright, kind: emitter, luminance: [1000, 1000, 1000]}
  - {name: dark, kind: emitter, luminance: [250, 250, 250]}
objects:
  - {type: rectangle, name: strip_0, material: bright, center: [-0.375, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_1, material: dark, center: [-0.325, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_2, material: bright, center: [-0.275, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_3, material: dark, center: [-0.225, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_4, material: bright, center: [-0.175, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_5, material: dark, center: [-0.125, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_6, material: bright, center: [-0.075, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_7, material: dark, center: [-0.025, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_8, material: bright, center: [0.025, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_9, material: dark, center: [0.075, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_10, material: bright, center: [0.125, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_11, material: dark, center: [0.175, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_12, material: bright, center: [0.225, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_13, material: dark, center: [0.275, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_14, material: bright, center: [0.325, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
  - {type: rectangle, name: strip_15, material: dark, center: [0.375, 0, 0.05], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.05, 0.8]}
patches:
  - {name: opening, origin: [-0.3, 0.15, 0], tangent: [1, 0, 0], normal: [0, 0, -1], width: 0.6, height: 0.3}
