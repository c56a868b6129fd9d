# iwm_dashboard: the greenhouse in a web browser and operators' actions. Defaults equal the
# schema (iwm_dashboard --help prints it); docs/dashboard.md.
dashboard:
  listen: 127.0.0.1:8080   # beyond loopback: HTTPS (tls_cert, tls_key) or insecure_http
  token_file: auto         # $XDG_STATE_HOME/iwm/dashboard.token, else /tmp/iwm-state-<uid>/
  database: ""             # the scheduler's SQLite, read-only ("": live only)
  tls_cert: ""
  tls_key: ""
  insecure_http: false
  rate_per_s: 2.0          # operator actions per client address, sustained
  burst: 10.0
  max_streams: 32          # open pages following the live stream
  chart_js: /usr/share/javascript/chart.js/chart.min.js   # Debian's libjs-chart.js
  answer_wait_s: 3.0       # how long an action waits for the scheduler's answer
  chart_points: 1500
  sim_truth: false         # simulation: chart the world's truth beside the estimates
