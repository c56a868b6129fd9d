# iwm_ugv: UGV missions with the simulated backend. Defaults equal the schema
# (iwm_ugv --help prints it).
ugv:
  backend: sim              # the vehicle: sim (a real UGV is one more UgvBackend)
  ugv_id: ugv1
  speed_m_per_s: 0.5
  handling_s: 15.0          # pick up / put down
  path: manhattan           # manhattan | euclidean
  capacity: 1
  mission_timeout_s: 900.0  # simulated seconds
  queue_limit: 8
  time_scale: 10.0          # simulated s of mission per wall s (demo: a few wall s per trip)
  wall_period_s: 0.02
  status_rate_hz: 4.0
  irrigation:
    mode: carried           # carried | workstation | any
    pump_l_per_min: 2.0
    max_volume_l: 5.0
  failures:
    seed: 1
    blocked_probability: 0.0
    blocked_slots: []
    stall_probability: 0.0
  state:
    # the command ledger (SQLite, WAL): every command id executed once, its answer kept for
    # repeats, also after a restart; auto = $XDG_STATE_HOME/iwm/ugv.db, else
    # /tmp/iwm-state-<uid>/ugv.db; :memory: = not persisted
    database: auto
    retention_days: 14.0
    max_entries: 20000
