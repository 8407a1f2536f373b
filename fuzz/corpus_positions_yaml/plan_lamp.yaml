# Gantry positions in visiting order (nfp-positions, docs/plan.md).
format: nfp-positions
format_version: 1
source: "nfp plan: 80 kept, 80 planned on opening from captures/lamp_80"
positions:
  - {latitude_deg: -90, longitude_deg: 0}
  - {latitude_deg: -70.69116931520662, longitude_deg: 25.714285714285715}
  - {latitude_deg: -70.69116931520662, longitude_deg: 77.14285714285714}
  - {latitude_deg: -70.69116931520662, longitude_deg: 128.57142857142858}
  - {latitude_deg: -70.69116931520662, longitude_deg: 180}
  - {latitude_deg: -70.69116931520662, longitude_deg: 231.42857142857142}
  - {latitude_deg: -5.986658043299678, longitude_deg: 212.35955056179776, planned: true, score: 0.007790694329844582}
  - {latitude_deg: -33.85073651293514, longitude_deg: 316.2162162162162, planned: true, score: 0.007602247808996484}
  - {latitude_deg: -29.870866197668082, longitude_deg: 128.57142857142858, planned: true, score: 0.0075832295494841565}
  - {latitude_deg: -29.870866197668082, longitude_deg: 231.42857142857142, planned: true, score: 0.007385044173270671}
