format: nfp-positions
format_version: 1
positions:
  - {latitude_deg: -90.5, longitude_deg: 0}
