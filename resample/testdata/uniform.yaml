# A test scene with a closed-form light field: a 40 m emitting panel just
# behind the lamp's opening patch, so every ray leaving the patch downwards
# carries L = 1000 cd/m^2 (Y), and the cell averages are 1000 times the
# inside fraction of each direction cell.
name: uniform
materials:
  - {name: panel, kind: emitter, luminance: [1000, 1000, 1000]}
objects:
  - {type: rectangle, name: panel, material: panel, center: [0, 0, 0.001], normal: [0, 0, -1], tangent: [1, 0, 0], size: [40, 40]}
patches:
  - {name: opening, origin: [-0.3, 0.15, 0], tangent: [1, 0, 0], normal: [0, 0, -1], width: 0.6, height: 0.3}
