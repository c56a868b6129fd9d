--- !!map
? svc
: rate_hz: !!float 1e3
  backend: "re\u0061l"
...
