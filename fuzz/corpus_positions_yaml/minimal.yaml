format: nfp-positions
format_version: 1
positions:
  - {latitude_deg: -90, longitude_deg: 0}
