svc: {rate_hz: 0x10, frames: "7", enabled: yes, offsets: [], scene: {pot: ~}}
