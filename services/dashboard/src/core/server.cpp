// The only translation unit that includes cpp-httplib. Debian builds it as a library with
// OpenSSL (HTTPS beyond loopback), zlib and brotli; pkg-config's flags say so to this header.
#include <httplib.h>

#include "iwm/dashboard/server.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "web_assets.hpp"

namespace iwm::dashboard {

namespace {

// With a charset, cpp-httplib leaves a response uncompressed: Debian's build would otherwise
// brotli every JSON and script at quality 11 for a browser that accepts it (measured: 530 ms
// for the 1,000-container overview's 400 kB on this machine, against 25 ms uncompressed).
constexpr const char* kJson = "application/json; charset=utf-8";
constexpr const char* kScript = "application/javascript; charset=utf-8";

void send_json(httplib::Response& res, int status, const nlohmann::json& j) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(j.dump(), kJson);
}

void send_error(httplib::Response& res, int status, const std::string& why) {
  send_json(res, status, {{"error", why}});
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

bool same_secret(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  const std::size_t n = std::max(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= static_cast<unsigned char>(x ^ y);
  }
  return diff == 0;
}

std::string load_or_create_token(const std::string& file) {
  struct stat st {};
  if (::stat(file.c_str(), &st) == 0) {
    if ((st.st_mode & 077) != 0) {
      throw std::runtime_error("token file " + file +
                               " is readable by others (chmod 600 it, or delete it for a new one)");
    }
    std::string t = read_file(file);
    while (!t.empty() && (t.back() == '\n' || t.back() == '\r' || t.back() == ' ')) t.pop_back();
    if (t.size() < 16) throw std::runtime_error("token file " + file + " holds no token (16+ characters)");
    return t;
  }
  std::random_device rd;
  static const char* hex = "0123456789abcdef";
  std::string t;
  for (int i = 0; i < 32; ++i) {
    const unsigned v = rd() & 0xffu;
    t += hex[v >> 4];
    t += hex[v & 15u];
  }
  const mode_t old = ::umask(077);
  {
    std::ofstream out(file, std::ios::trunc);
    out << t << "\n";
    if (!out) {
      ::umask(old);
      throw std::runtime_error("cannot write the token file " + file);
    }
  }
  ::umask(old);
  ::chmod(file.c_str(), 0600);
  return t;
}

std::string export_static(const DashboardServer& documents, const std::vector<std::string>& ids,
                          const std::string& chart_js, const std::string& dir) {
  namespace fs = std::filesystem;
  const std::string chart = read_file(chart_js);
  if (chart.empty()) throw std::runtime_error("Chart.js not found at " + chart_js);
  fs::create_directories(fs::path(dir) / "static");
  const nlohmann::json containers = documents.containers(ids);
  const nlohmann::json data{{"overview", documents.overview()},
                            {"plan", documents.plan()},
                            {"health", documents.health()},
                            {"water", documents.water()},
                            {"containers", containers}};
  // The page as served, its assets relative (file:// opens it) and its data a script: a
  // browser refuses fetch() of local files.
  std::string html = web::kIndexHtml;
  for (std::size_t p = html.find("\"/static/"); p != std::string::npos; p = html.find("\"/static/", p)) {
    html.erase(p + 1, 1);
  }
  const std::string app = "<script src=\"static/app.js\"";
  html.insert(html.find(app), "<script src=\"static/data.js\"></script>\n");
  const auto write = [&](const std::string& name, const std::string& body) {
    std::ofstream out(fs::path(dir) / name, std::ios::binary | std::ios::trunc);
    out << body;
    if (!out) throw std::runtime_error("cannot write " + (fs::path(dir) / name).string());
  };
  write("report.html", html);
  write("static/app.js", web::kAppJs);
  write("static/style.css", web::kStyleCss);
  write("static/chart.min.js", chart);
  // </script> inside a string would end the script: JSON escapes '/' nowhere, so do it here.
  std::string js = data.dump();
  for (std::size_t p = js.find("</"); p != std::string::npos; p = js.find("</", p + 3)) {
    js.replace(p, 2, "<\\/");
  }
  write("static/data.js", "window.IWM_STATIC = " + js + ";\n");
  return (fs::path(dir) / "report.html").string();
}

bool DashboardServer::loopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

DashboardServer::DashboardServer(ServerOptions o, LiveState& live, const HistoryDb* history,
                                 ActionSink& sink, KnownContainers known)
    : o_(std::move(o)), live_(live), history_(history), sink_(sink), known_(std::move(known)) {}

DashboardServer::~DashboardServer() { stop(); }

std::string DashboardServer::url() const {
  const bool tls = !o_.tls_cert.empty();
  const std::string h = o_.host == "0.0.0.0" ? "127.0.0.1" : o_.host;
  return std::string(tls ? "https://" : "http://") + h + ":" + std::to_string(port_) + "/";
}

void DashboardServer::start() {
  if (o_.token.empty()) throw std::runtime_error("no operator token");
  chart_js_ = read_file(o_.chart_js);
  if (chart_js_.empty()) {
    throw std::runtime_error("Chart.js not found at " + o_.chart_js +
                             " (Debian package libjs-chart.js; --chart-js FILE)");
  }
  const bool tls = !o_.tls_cert.empty() || !o_.tls_key.empty();
  if (!loopback(o_.host) && !tls && !o_.insecure_http) {
    throw std::runtime_error("listening on " + o_.host +
                             " beyond loopback needs --tls-cert and --tls-key (the token would "
                             "cross the network in clear), or --insecure-http on a trusted network");
  }
  if (tls) {
    if (o_.tls_cert.empty() || o_.tls_key.empty()) {
      throw std::runtime_error("HTTPS needs both --tls-cert and --tls-key");
    }
    auto s = std::make_unique<httplib::SSLServer>(o_.tls_cert.c_str(), o_.tls_key.c_str());
    if (!s->is_valid()) {
      throw std::runtime_error("cannot use the TLS certificate " + o_.tls_cert + " and key " +
                               o_.tls_key + " (unreadable or not a matching PEM pair)");
    }
    server_ = std::move(s);
  } else {
    server_ = std::make_unique<httplib::Server>();
  }
  const int threads = o_.max_streams + 8;  // every live stream holds one
  server_->new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  server_->set_payload_max_length(64 * 1024);
  // Small responses go out at once (measured: app.js took 66 ms to arrive with Nagle's
  // algorithm against the browser's delayed ACK).
  server_->set_tcp_nodelay(true);
  server_->set_read_timeout(10, 0);
  routes();
  if (o_.port == 0) {
    port_ = server_->bind_to_any_port(o_.host);
    if (port_ <= 0) throw std::runtime_error("cannot listen on " + o_.host);
  } else {
    if (!server_->bind_to_port(o_.host, o_.port)) {
      throw std::runtime_error("cannot listen on " + o_.host + ":" + std::to_string(o_.port) +
                               " (in use, or not an address of this host)");
    }
    port_ = o_.port;
  }
  thread_ = std::thread([this] { server_->listen_after_bind(); });
  // Serving before start() returns: a stop() before the thread runs would not stop it.
  for (int i = 0; i < 5000 && !server_->is_running(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

void DashboardServer::stop() {
  live_.stop();  // open live streams return
  if (server_) server_->stop();
  if (thread_.joinable()) thread_.join();
}

bool DashboardServer::take_token(const std::string& client) {
  std::lock_guard<std::mutex> lock(bucket_mutex_);
  const auto now = std::chrono::steady_clock::now();
  // A scan of addresses: start over (before taking a reference into the map).
  if (buckets_.size() >= 10000 && buckets_.count(client) == 0) buckets_.clear();
  auto [it, fresh] = buckets_.try_emplace(client, Bucket{o_.burst, now});
  auto& b = it->second;
  if (!fresh) {
    b.tokens = std::min(o_.burst,
                        b.tokens + o_.rate_per_s * std::chrono::duration<double>(now - b.last).count());
    b.last = now;
  }
  if (b.tokens < 1.0) return false;
  b.tokens -= 1.0;
  return true;
}

std::map<std::string, ContainerLive> DashboardServer::merged() const {
  std::map<std::string, ContainerLive> out;
  for (const auto& k : known_) out[k.id] = k;
  if (history_ != nullptr) {
    for (const auto& r : history_->containers()) {
      auto& c = out[r.id];
      c.id = r.id;
      c.slot = r.slot;
      c.texture = r.texture;
      c.location = r.location;
      c.depletion_mm = r.depletion_mm;
      c.sigma_mm = r.sigma_mm;
      if (r.taw_mm > 0) {
        c.taw_mm = r.taw_mm;
        c.raw_mm = r.raw_mm;
      }
      if (c.taw_mm > 0) c.available_water_pct = 100.0 * (1.0 - r.depletion_mm / c.taw_mm);
      c.last_visit_s = r.last_visit_s;
      c.last_irrigation_l = r.last_irrigation_l;
      c.visits = r.visits;
      c.stamp_s = r.belief_time_s;
    }
  }
  for (const auto& [id, c] : live_.containers()) {
    auto it = out.find(id);
    if (it == out.end() || c.stamp_s >= it->second.stamp_s) out[id] = c;
  }
  return out;
}

bool DashboardServer::known(const std::string& id) const {
  for (const auto& k : known_) {
    if (k.id == id) return true;
  }
  const auto m = merged();
  return m.count(id) != 0;
}

nlohmann::json DashboardServer::overview() const {
  const auto containers = merged();
  const auto assessments = live_.assessments();
  const auto events = live_.events();
  nlohmann::json tiles = nlohmann::json::array();
  std::map<std::string, int> bands{{"0-25", 0}, {"25-50", 0}, {"50-75", 0}, {"75-100", 0}};
  int alerts_total = 0;
  for (const auto& [id, c] : containers) {
    nlohmann::json t = to_json(c);
    const auto a = assessments.find(id);
    std::string band = band_of(c.available_water_pct);
    double confidence = -1;
    if (a != assessments.end()) {
      confidence = a->second.confidence;
      t["last_assessment"] = to_json(a->second);
    }
    t["band"] = band;
    t["confidence"] = confidence;
    t["sigma_pct"] = c.taw_mm > 0 ? 100.0 * c.sigma_mm / c.taw_mm : 0.0;
    nlohmann::json alerts = nlohmann::json::array();
    const double raw_pct = c.taw_mm > 0 ? 100.0 * (1.0 - c.raw_mm / c.taw_mm) : 0.0;
    if (c.taw_mm > 0 && c.available_water_pct < raw_pct) {
      alerts.push_back("below readily available water: the plant may be stressed");
    }
    if (confidence >= 0 && confidence < 0.5) alerts.push_back("last assessment of low confidence");
    for (const auto& e : events) {
      if (e.container_id != id) continue;
      if (e.kind == "irrigation" && (e.status == "failed" || e.status == "rejected")) {
        alerts.push_back("irrigation " + e.id + " " + e.status + ": " + e.reason);
      }
      if (e.kind == "operator" && e.status == "rejected") {
        alerts.push_back("operator " + e.action + " rejected: " + e.reason);
      }
    }
    if (const auto tr = live_.truth(id)) {
      t["truth_available_water_pct"] = tr->available_water_pct;
    }
    alerts_total += static_cast<int>(alerts.size());
    t["alerts"] = alerts;
    ++bands[band];
    tiles.push_back(std::move(t));
  }
  double now = live_.now_s();
  for (const auto& [id, c] : containers) now = std::max(now, c.stamp_s);  // the record's, offline
  return {{"now_s", now},
          {"schedule_paused", live_.schedule_paused()},
          {"bands", bands},
          {"alerts", alerts_total},
          {"history", history_ != nullptr ? history_->path() : ""},
          {"containers", tiles}};
}

std::string DashboardServer::overview_text() {
  std::lock_guard<std::mutex> lock(overview_mutex_);
  const auto now = std::chrono::steady_clock::now();
  const std::uint64_t seq = live_.last_seq();
  if (seq != overview_seq_ || now - overview_at_ > std::chrono::seconds(1)) {
    overview_cache_ = overview().dump();
    overview_seq_ = seq;
    overview_at_ = now;
  }
  return overview_cache_;
}

nlohmann::json DashboardServer::container(const std::string& id) const {
  return container_of(id, merged());
}

nlohmann::json DashboardServer::containers(const std::vector<std::string>& ids) const {
  const auto all = merged();  // once for all of them
  nlohmann::json out = nlohmann::json::object();
  for (const auto& id : ids) out[id] = container_of(id, all);
  return out;
}

nlohmann::json DashboardServer::container_of(const std::string& id,
                                             const std::map<std::string, ContainerLive>& all) const {
  const auto it = all.find(id);
  if (it == all.end()) return nullptr;
  nlohmann::json out{{"container", to_json(it->second)}};
  nlohmann::json assessments = nlohmann::json::array();
  nlohmann::json water = nlohmann::json::array();
  nlohmann::json irrigations = nlohmann::json::array();
  nlohmann::json visits = nlohmann::json::array();
  nlohmann::json commands = nlohmann::json::array();
  if (history_ != nullptr) {
    water = history_->water(id, -1e18, o_.chart_points);
    assessments = history_->assessments(id, -1e18);
    irrigations = history_->irrigations(id, -1e18);
    visits = history_->visits(id, 50);
    for (auto& c : history_->operator_commands(200)) {
      if (c["container_id"] == id) commands.push_back(std::move(c));
    }
  }
  // What arrived live and is not on record (no database, or newer than its last read).
  double last_recorded = -1e18;
  for (const auto& a : assessments) last_recorded = std::max(last_recorded, a["time_s"].get<double>());
  for (const auto& a : live_.assessments_of(id)) {
    if (a.time_s > last_recorded) assessments.push_back(to_json(a));
  }
  nlohmann::json truth = nlohmann::json::array();
  for (const auto& t : live_.truth_of(id)) {
    truth.push_back({{"time_s", t.time_s}, {"available_water_pct", t.available_water_pct}});
  }
  nlohmann::json events = nlohmann::json::array();
  for (const auto& e : live_.events(id)) events.push_back(to_json(e));
  out["water"] = water;
  out["assessments"] = assessments;
  out["irrigations"] = irrigations;
  out["visits"] = visits;
  out["truth"] = truth;
  out["events"] = events;
  out["operator_commands"] = commands;
  out["history"] = history_ != nullptr ? "database" : "live only (since the dashboard started)";
  return out;
}

nlohmann::json DashboardServer::plan() const {
  nlohmann::json v = nlohmann::json::array();
  const auto containers = merged();
  for (const auto& p : live_.plan()) {
    nlohmann::json j{{"container_id", p.container_id}, {"due_s", p.due_s}, {"reason", p.reason}};
    if (const auto c = containers.find(p.container_id); c != containers.end()) {
      j["slot"] = c->second.slot;
    }
    v.push_back(std::move(j));
  }
  nlohmann::json ugvs = nlohmann::json::array();
  for (const auto& [id, u] : live_.ugvs()) ugvs.push_back(to_json(u));
  return {{"now_s", live_.now_s()}, {"paused", live_.schedule_paused()}, {"visits", v},
          {"ugvs", ugvs}};
}

nlohmann::json DashboardServer::health() const {
  const auto now = std::chrono::system_clock::now();
  nlohmann::json s = nlohmann::json::array();
  int problems = 0;
  for (const auto& [name, h] : live_.health()) {
    const bool silent = live_.silent(h, now);
    if (silent || h.state != "ok" || !h.unmatched_peers.empty()) ++problems;
    s.push_back(to_json(h, silent, now));
  }
  nlohmann::json errors = nlohmann::json::array();
  for (const auto& e : live_.events()) {
    if (e.status == "failed" || e.status == "rejected") errors.push_back(to_json(e));
  }
  return {{"services", s}, {"problems", problems}, {"errors", errors}};
}

nlohmann::json DashboardServer::water() const {
  if (history_ != nullptr) {
    auto w = history_->water_used();
    w["source"] = "database";
    return w;
  }
  // Live only: the applied irrigations heard since start.
  std::map<std::string, double> per;
  double total = 0;
  for (const auto& e : live_.events()) {
    if (e.kind != "irrigation" || e.status != "applied") continue;
    per[e.container_id] += e.volume_l;
    total += e.volume_l;
  }
  nlohmann::json pc = nlohmann::json::array();
  for (const auto& [id, l] : per) {
    pc.push_back({{"container_id", id}, {"total_l", l}, {"days", nlohmann::json::object()}});
  }
  return {{"season_l", total}, {"per_container", pc}, {"per_day", nlohmann::json::array()},
          {"source", "live only (since the dashboard started)"}};
}

void DashboardServer::routes() {
  auto& s = *server_;
  s.set_default_headers({{"X-Content-Type-Options", "nosniff"},
                         {"Referrer-Policy", "no-referrer"},
                         {"Content-Security-Policy",
                          "default-src 'self'; style-src 'self'; img-src 'self' data:; "
                          "frame-ancestors 'none'"}});
  const auto page = [](const char* body, const char* type) {
    return [body, type](const httplib::Request&, httplib::Response& res) {
      res.set_content(body, type);
    };
  };
  s.Get("/", page(web::kIndexHtml, "text/html; charset=utf-8"));
  s.Get("/static/app.js", page(web::kAppJs, kScript));
  s.Get("/static/style.css", page(web::kStyleCss, "text/css; charset=utf-8"));
  s.Get("/static/chart.min.js", [this](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "max-age=86400");
    res.set_content(chart_js_, kScript);
  });
  s.Get("/favicon.ico", [](const httplib::Request&, httplib::Response& res) { res.status = 204; });
  s.Get("/api/overview", [this](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(overview_text(), kJson);
  });
  s.Get(R"(/api/containers/([^/]+))", [this](const httplib::Request& req, httplib::Response& res) {
    const auto j = container(req.matches[1]);
    if (j.is_null()) return send_error(res, 404, "unknown container '" + std::string(req.matches[1]) + "'");
    send_json(res, 200, j);
  });
  s.Get("/api/plan", [this](const httplib::Request&, httplib::Response& res) {
    send_json(res, 200, plan());
  });
  s.Get("/api/health", [this](const httplib::Request&, httplib::Response& res) {
    send_json(res, 200, health());
  });
  s.Get("/api/water", [this](const httplib::Request&, httplib::Response& res) {
    send_json(res, 200, water());
  });
  s.Get("/api/events", [this](const httplib::Request& req, httplib::Response& res) {
    if (streams_.load() >= o_.max_streams) {
      return send_error(res, 503, "too many open live streams (" + std::to_string(o_.max_streams) + ")");
    }
    // A reconnecting EventSource says where it was; a new one starts from now.
    auto last = std::make_shared<std::uint64_t>(live_.last_seq());
    if (req.has_header("Last-Event-ID")) {
      try {
        *last = std::stoull(req.get_header_value("Last-Event-ID"));
      } catch (const std::exception&) {
      }
    }
    auto hello = std::make_shared<bool>(true);
    ++streams_;
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Accel-Buffering", "no");
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, last, hello](std::size_t, httplib::DataSink& sink) {
          if (*hello) {
            *hello = false;
            const std::string h = "retry: 1000\nevent: hello\ndata: {\"seq\":" +
                                  std::to_string(*last) + "}\n\n";
            return sink.write(h.data(), h.size());
          }
          const auto changes = live_.changes_after(*last, std::chrono::milliseconds(10000));
          if (live_.stopped()) {
            sink.done();
            return false;
          }
          std::string out;
          if (changes.empty()) out = ": keep-alive\n\n";
          for (const auto& c : changes) {
            out += "id: " + std::to_string(c.seq) + "\nevent: " + c.type + "\ndata: " + c.data + "\n\n";
            *last = c.seq;
          }
          return sink.write(out.data(), out.size());
        },
        [this](bool) { --streams_; });
  });

  // Operators' actions. The token travels in the Authorization header only: no cookie, so a
  // page of another origin cannot make the browser send it (CSRF), and no CORS answer lets
  // another origin's script read or send one.
  const auto act = [this](const httplib::Request& req, httplib::Response& res,
                          OperatorAction a) {
    if (!take_token(req.remote_addr)) {
      res.set_header("Retry-After", "1");
      return send_error(res, 429, "too many requests from " + req.remote_addr);
    }
    const std::string auth = req.get_header_value("Authorization");
    const std::string prefix = "Bearer ";
    if (auth.rfind(prefix, 0) != 0 || !same_secret(auth.substr(prefix.size()), o_.token)) {
      res.set_header("WWW-Authenticate", "Bearer realm=\"iwm\"");
      return send_error(res, 401, "a valid operator token is required (Authorization: Bearer)");
    }
    if (req.has_header("Origin")) {
      const std::string origin = req.get_header_value("Origin");
      const std::string host = req.get_header_value("Host");
      if (origin != "http://" + host && origin != "https://" + host) {
        return send_error(res, 403, "cross-origin request refused (Origin " + origin + ")");
      }
    }
    if (!a.container_id.empty() && !known(a.container_id)) {
      return send_error(res, 404, "unknown container '" + a.container_id + "'");
    }
    a.source = "dashboard " + req.remote_addr;
    const ActionResult r = sink_.send(a, o_.answer_wait);
    nlohmann::json j{{"command_id", r.command_id}, {"action", a.action},
                     {"container_id", a.container_id}, {"status", r.status},
                     {"reason", r.reason}};
    if (!r.answered) {
      j["status"] = "sent";
      j["reason"] = "sent to the scheduler; no answer within " +
                    std::to_string(o_.answer_wait.count()) + " ms (is it running?)";
      return send_json(res, 504, j);
    }
    const int code = r.status == "executed" ? 200 : r.status == "accepted" ? 202 : 409;
    send_json(res, code, j);
  };
  const auto body_number = [](const httplib::Request& req, const char* key, double& out,
                              std::string& why) {
    try {
      const auto j = nlohmann::json::parse(req.body);
      if (!j.is_object() || !j.contains(key) || !j[key].is_number()) {
        why = std::string("the body must be JSON with a number \"") + key + "\"";
        return false;
      }
      out = j[key].get<double>();
      if (!std::isfinite(out) || out <= 0) {
        why = std::string("\"") + key + "\" must be a positive number";
        return false;
      }
      return true;
    } catch (const std::exception&) {
      why = std::string("the body must be JSON with a number \"") + key + "\"";
      return false;
    }
  };
  for (const char* action : {"visit", "pause", "resume"}) {
    s.Post(std::string(R"(/api/containers/([^/]+)/)") + action,
           [act, action](const httplib::Request& req, httplib::Response& res) {
             act(req, res, OperatorAction{action, req.matches[1], 0, 0, ""});
           });
  }
  s.Post(R"(/api/containers/([^/]+)/irrigate)",
         [act, body_number](const httplib::Request& req, httplib::Response& res) {
           double ml = 0;
           std::string why;
           if (!body_number(req, "ml", ml, why)) return send_error(res, 400, why);
           act(req, res, OperatorAction{"irrigate", req.matches[1], ml, 0, ""});
         });
  s.Post(R"(/api/containers/([^/]+)/skip)",
         [act, body_number](const httplib::Request& req, httplib::Response& res) {
           double hours = 24;
           std::string why;
           if (!req.body.empty() && !body_number(req, "hours", hours, why)) {
             return send_error(res, 400, why);
           }
           act(req, res, OperatorAction{"skip", req.matches[1], 0, hours, ""});
         });
  s.Post("/api/schedule/pause", [act](const httplib::Request& req, httplib::Response& res) {
    act(req, res, OperatorAction{"pause_schedule", "", 0, 0, ""});
  });
  s.Post("/api/schedule/resume", [act](const httplib::Request& req, httplib::Response& res) {
    act(req, res, OperatorAction{"resume_schedule", "", 0, 0, ""});
  });
}

}  // namespace iwm::dashboard
