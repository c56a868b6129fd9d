svc:
  rate_hz: .nan
  frames: 1e400
  backend: [sim]
  offsets: {a: 1}
  unknown_key: 3
other: &a [*a]
