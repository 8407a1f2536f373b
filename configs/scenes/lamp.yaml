# A ceiling-mounted fluorescent troffer, 0.6 m x 0.3 m opening (the paper's
# "lamp" scene): two T8 tubes in a white diffuse reflector housing, with
# specular louver blades across the opening. The ceiling plane is z = 0; the
# housing rises to z = 0.08 m; light leaves downwards (-z).
name: lamp
materials:
  - {name: tube, kind: emitter, luminance: [16500, 15000, 12000]}  # Y ~ 15100 cd/m^2, warm white
  - {name: reflector, kind: diffuse, albedo: [0.85, 0.85, 0.85]}
  - {name: blade, kind: mirror, reflectance: [0.9, 0.9, 0.9]}
objects:
  # Two tubes, 26 mm diameter (T8), 0.56 m long, along x.
  - {type: tube, name: tube_a, material: tube, center: [0, -0.06, 0.05], axis: [1, 0, 0], radius: 0.013, length: 0.56}
  - {type: tube, name: tube_b, material: tube, center: [0, 0.06, 0.05], axis: [1, 0, 0], radius: 0.013, length: 0.56}
  # Housing: back plate and four side walls, slightly larger than the opening.
  - {type: rectangle, name: back, material: reflector, center: [0, 0, 0.08], normal: [0, 0, -1], tangent: [1, 0, 0], size: [0.61, 0.31]}
  - {type: rectangle, name: wall_xm, material: reflector, center: [-0.305, 0, 0.04], normal: [1, 0, 0], tangent: [0, 1, 0], size: [0.31, 0.08]}
  - {type: rectangle, name: wall_xp, material: reflector, center: [0.305, 0, 0.04], normal: [-1, 0, 0], tangent: [0, 1, 0], size: [0.31, 0.08]}
  - {type: rectangle, name: wall_ym, material: reflector, center: [0, -0.155, 0.04], normal: [0, 1, 0], tangent: [1, 0, 0], size: [0.61, 0.08]}
  - {type: rectangle, name: wall_yp, material: reflector, center: [0, 0.155, 0.04], normal: [0, -1, 0], tangent: [1, 0, 0], size: [0.61, 0.08]}
  # Eleven mirror blades, 1 mm thick and 30 mm deep, across the opening every
  # 50 mm; they stop 1 mm above the opening plane.
  - {type: louvers, name: blade, material: blade, count: 11, first_center: [-0.25, 0, 0.016], step: [0.05, 0, 0], size: [0.001, 0.3, 0.03]}
patches:
  # The opening; normal down, out of the luminaire. B = N x T = -y.
  - {name: opening, origin: [-0.3, 0.15, 0], tangent: [1, 0, 0], normal: [0, 0, -1], width: 0.6, height: 0.3}
