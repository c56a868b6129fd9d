arm:
  safety:
    force_limit_n: -5.0
