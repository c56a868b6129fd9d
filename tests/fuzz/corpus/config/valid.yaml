svc:
  rate_hz: 250
  scene:
    pot:
      top_diameter_m: 0.21
  frames: 3
  enabled: false
  backend: file
  offsets: [0.01, -0.02, 0.5]
  containers:
    - id: pepper-01
      slot: A1
