# A cluster of emitting spheres of different colours and luminances (the
# paper's "spheres" scene, kept simple: the spheres glow themselves; nothing
# reflects, so the tracer does no bounces). The cluster hangs above the
# patch, which faces down (-z).
name: spheres
materials:
  - {name: warm, kind: emitter, luminance: [3000, 2000, 1000]}
  - {name: cool, kind: emitter, luminance: [800, 1200, 2500]}
  - {name: red, kind: emitter, luminance: [4000, 300, 200]}
  - {name: green, kind: emitter, luminance: [300, 2500, 400]}
  - {name: dim, kind: emitter, luminance: [400, 400, 400], profile: cosine, exponent: 1}
objects:
  - {type: sphere, material: warm, center: [0.0, 0.0, 0.12], radius: 0.05}
  - {type: sphere, material: cool, center: [0.07, 0.04, 0.08], radius: 0.03}
  - {type: sphere, material: red, center: [-0.06, 0.05, 0.09], radius: 0.025}
  - {type: sphere, material: green, center: [-0.03, -0.07, 0.07], radius: 0.03}
  - {type: sphere, material: dim, center: [0.05, -0.05, 0.17], radius: 0.04}
  - {type: sphere, material: cool, center: [-0.07, -0.01, 0.18], radius: 0.02}
patches:
  # 0.3 m square under the cluster, normal down; B = N x T = -y.
  - {name: below, origin: [-0.15, 0.15, 0], tangent: [1, 0, 0], normal: [0, 0, -1], width: 0.3, height: 0.3}
