svc:
  ? [rate_hz]
  : 5
? {a: 1}
: x
