// The dashboard's web server as a browser or a script meets it, over real HTTP on loopback:
// its documents, the live stream, and operators' actions (token, rate limit, origin checks).
#include <gtest/gtest.h>
#include <httplib.h>
#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "iwm/dashboard/config.hpp"
#include "iwm/dashboard/server.hpp"

namespace iwm::dashboard {
namespace {

using namespace std::chrono_literals;

class RecordingSink : public ActionSink {
 public:
  ActionResult send(const OperatorAction& a, std::chrono::milliseconds) override {
    std::lock_guard<std::mutex> lock(m);
    sent.push_back(a);
    ActionResult r{"op-test-" + std::to_string(sent.size()), answer_status, "because", answer};
    return r;
  }
  std::vector<OperatorAction> actions() {
    std::lock_guard<std::mutex> lock(m);
    return sent;
  }
  std::string answer_status = "accepted";
  bool answer = true;

 private:
  std::mutex m;
  std::vector<OperatorAction> sent;
};

const std::string kToken = "0123456789abcdef0123456789abcdef";

ContainerLive container(const std::string& id, double aw) {
  ContainerLive c;
  c.id = id;
  c.slot = "R1S" + id;
  c.texture = "medium";
  c.location = "slot";
  c.taw_mm = 20.0;
  c.raw_mm = 10.0;
  c.depletion_mm = 20.0 * (1.0 - aw / 100.0);
  c.available_water_pct = aw;
  c.stamp_s = 100.0;
  return c;
}

struct DashboardHttp : ::testing::Test {
  LiveState live;
  RecordingSink sink;
  std::unique_ptr<DashboardServer> server;
  void SetUp() override { start({}); }
  void start(ServerOptions o) {
    if (server) server->stop();
    o.host = "127.0.0.1";
    o.port = 0;
    o.token = kToken;
    server = std::make_unique<DashboardServer>(o, live, nullptr, sink,
                                               KnownContainers{container("c01", 80.0)});
    server->start();
  }
  httplib::Client client() {
    httplib::Client c("127.0.0.1", server->port());
    c.set_read_timeout(5, 0);
    return c;
  }
  void TearDown() override { server->stop(); }
};

TEST_F(DashboardHttp, TheOverviewHasEveryContainerWithItsBandAndAlerts) {
  live.on_status(container("c02", 30.0));  // below RAW (50 %): an alert
  auto c = client();
  const auto res = c.Get("/api/overview");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  const auto j = nlohmann::json::parse(res->body);
  ASSERT_EQ(j["containers"].size(), 2u);
  EXPECT_EQ(j["containers"][0]["id"], "c01");
  EXPECT_EQ(j["containers"][0]["band"], "75-100");
  EXPECT_EQ(j["containers"][1]["band"], "25-50");
  EXPECT_EQ(j["containers"][1]["alerts"].size(), 1u);
  EXPECT_EQ(j["bands"]["25-50"], 1);
  // The pages and Chart.js come from this host.
  const auto page = c.Get("/");
  ASSERT_TRUE(page);
  EXPECT_NE(page->body.find("/static/chart.min.js"), std::string::npos);
  const auto chart = c.Get("/static/chart.min.js");
  ASSERT_TRUE(chart);
  EXPECT_EQ(chart->status, 200);
  EXPECT_GT(chart->body.size(), 100000u);
  EXPECT_EQ(c.Get("/api/containers/zz")->status, 404);
}

TEST_F(DashboardHttp, AnActionWithoutAValidTokenIsRefusedAndNothingIsSent) {
  auto c = client();
  auto res = c.Post("/api/containers/c01/visit", "", "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 401);
  res = c.Post("/api/containers/c01/visit", {{"Authorization", "Bearer wrong"}}, "",
               "application/json");
  EXPECT_EQ(res->status, 401);
  res = c.Post("/api/containers/c01/visit", {{"Authorization", kToken}}, "", "application/json");
  EXPECT_EQ(res->status, 401);  // not a Bearer header
  EXPECT_TRUE(sink.actions().empty());
}

TEST_F(DashboardHttp, AnActionWithTheTokenReachesTheSinkWithItsValues) {
  auto c = client();
  const httplib::Headers auth{{"Authorization", "Bearer " + kToken}};
  auto res = c.Post("/api/containers/c01/irrigate", auth, R"({"ml": 250})", "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 202) << res->body;
  const auto j = nlohmann::json::parse(res->body);
  EXPECT_EQ(j["status"], "accepted");
  EXPECT_EQ(j["command_id"], "op-test-1");
  sink.answer_status = "executed";
  EXPECT_EQ(c.Post("/api/schedule/pause", auth, "", "application/json")->status, 200);
  sink.answer_status = "rejected";
  EXPECT_EQ(c.Post("/api/containers/c01/pause", auth, "", "application/json")->status, 409);
  sink.answer = false;
  EXPECT_EQ(c.Post("/api/containers/c01/skip", auth, R"({"hours": 6})", "application/json")->status,
            504);
  const auto sent = sink.actions();
  ASSERT_EQ(sent.size(), 4u);
  EXPECT_EQ(sent[0].action, "irrigate");
  EXPECT_EQ(sent[0].container_id, "c01");
  EXPECT_DOUBLE_EQ(sent[0].volume_ml, 250.0);
  EXPECT_EQ(sent[1].action, "pause_schedule");
  EXPECT_EQ(sent[2].action, "pause");
  EXPECT_DOUBLE_EQ(sent[3].hours, 6.0);
  // Malformed bodies, unknown containers and other origins are refused before anything is sent.
  EXPECT_EQ(c.Post("/api/containers/c01/irrigate", auth, R"({"ml": "lots"})", "application/json")->status, 400);
  EXPECT_EQ(c.Post("/api/containers/c01/irrigate", auth, R"({"ml": -5})", "application/json")->status, 400);
  EXPECT_EQ(c.Post("/api/containers/c01/irrigate", auth, "not json", "application/json")->status, 400);
  EXPECT_EQ(c.Post("/api/containers/nope/visit", auth, "", "application/json")->status, 404);
  httplib::Headers cross = auth;
  cross.emplace("Origin", "http://evil.example");
  EXPECT_EQ(c.Post("/api/containers/c01/visit", cross, "", "application/json")->status, 403);
  EXPECT_EQ(sink.actions().size(), 4u);
}

TEST_F(DashboardHttp, ActionsAreRateLimitedPerClientWrongTokensIncluded) {
  ServerOptions o;
  o.burst = 3;
  o.rate_per_s = 0.01;
  start(o);
  auto c = client();
  int refused = 0, limited = 0;
  for (int i = 0; i < 6; ++i) {
    const int s = c.Post("/api/containers/c01/visit", {{"Authorization", "Bearer guess"}}, "",
                         "application/json")->status;
    refused += s == 401;
    limited += s == 429;
  }
  EXPECT_EQ(refused, 3);
  EXPECT_EQ(limited, 3);
  // With the right token now: still limited (the guesses spent the bucket).
  EXPECT_EQ(c.Post("/api/containers/c01/visit", {{"Authorization", "Bearer " + kToken}}, "",
                   "application/json")->status,
            429);
  EXPECT_TRUE(sink.actions().empty());
}

TEST_F(DashboardHttp, ALiveStreamCarriesANewAssessmentWithinASecond) {
  std::atomic<bool> got{false};
  std::atomic<bool> hello{false};
  std::string seen;
  std::chrono::steady_clock::time_point when;
  std::thread reader([&] {
    httplib::Client c("127.0.0.1", server->port());
    c.set_read_timeout(5, 0);
    c.Get("/api/events", [&](const char* data, size_t n) {
      seen.append(data, n);
      if (seen.find("event: hello") != std::string::npos) hello = true;
      if (seen.find("event: assessment") != std::string::npos) {
        when = std::chrono::steady_clock::now();
        got = true;
        return false;  // close
      }
      return true;
    });
  });
  for (int i = 0; i < 200 && !hello; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_TRUE(hello.load());
  AssessmentLive a;
  a.container_id = "c01";
  a.visit_id = "v7";
  a.available_water_pct = 61.5;
  a.band = "50-75";
  const auto t0 = std::chrono::steady_clock::now();
  live.on_assessment(a);
  reader.join();
  ASSERT_TRUE(got.load()) << seen;
  EXPECT_LT(std::chrono::duration<double>(when - t0).count(), 1.0);
  EXPECT_NE(seen.find("\"visit_id\":\"v7\""), std::string::npos) << seen;
}

TEST(DashboardExport, WritesTheSamePagesWithTheirDataAsAStaticReport) {
  LiveState live;
  RecordingSink sink;
  ServerOptions o;
  ContainerLive c = container("c01", 55.0);
  c.operator_hold = "</script><script>alert(1)</script>";  // text from the graph, escaped
  DashboardServer documents(o, live, nullptr, sink, {c});
  const auto dir = std::filesystem::temp_directory_path() /
                   ("iwm-dash-export-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const std::string report = export_static(documents, {"c01"}, o.chart_js, dir.string());
  std::ifstream in(report);
  const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(html.find("src=\"static/data.js\""), std::string::npos);
  EXPECT_NE(html.find("src=\"static/chart.min.js\""), std::string::npos);
  EXPECT_EQ(html.find("\"/static/"), std::string::npos);  // relative: it opens from file://
  std::ifstream d(dir / "static" / "data.js");
  const std::string data((std::istreambuf_iterator<char>(d)), std::istreambuf_iterator<char>());
  EXPECT_EQ(data.rfind("window.IWM_STATIC = ", 0), 0u);
  EXPECT_EQ(data.find("</script>"), std::string::npos);
  EXPECT_NE(data.find("\"c01\""), std::string::npos);
  EXPECT_GT(std::filesystem::file_size(dir / "static" / "chart.min.js"), 100000u);
  std::filesystem::remove_all(dir);
}

TEST(DashboardServer, RefusesToServeBeyondLoopbackWithoutTls) {
  LiveState live;
  RecordingSink sink;
  ServerOptions o;
  o.host = "0.0.0.0";
  o.port = 0;
  o.token = kToken;
  DashboardServer s(o, live, nullptr, sink, {});
  try {
    s.start();
    FAIL() << "started beyond loopback over plain HTTP";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--tls-cert"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(DashboardServer::loopback("127.0.0.1"));
  EXPECT_TRUE(DashboardServer::loopback("::1"));
  EXPECT_FALSE(DashboardServer::loopback("192.168.1.5"));
}

TEST(DashboardServer, ServesHttpsWithACertificateBeyondLoopbackToo) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("iwm-dash-tls-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string cert = (dir / "cert.pem").string(), key = (dir / "key.pem").string();
  const std::string cmd = "openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes "
                          "-days 1 -subj /CN=localhost -keyout " + key + " -out " + cert +
                          " 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  LiveState live;
  RecordingSink sink;
  ServerOptions o;
  o.host = "0.0.0.0";  // beyond loopback: allowed with TLS
  o.port = 0;
  o.token = kToken;
  o.tls_cert = cert;
  o.tls_key = key;
  DashboardServer s(o, live, nullptr, sink, {container("c01", 70.0)});
  s.start();
  EXPECT_EQ(s.url().rfind("https://", 0), 0u) << s.url();
  httplib::SSLClient c("127.0.0.1", s.port());
  c.enable_server_certificate_verification(false);  // self-signed for the test
  const auto res = c.Post("/api/containers/c01/visit", {{"Authorization", "Bearer " + kToken}},
                          "", "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 202);
  httplib::Client plain("127.0.0.1", s.port());
  EXPECT_FALSE(plain.Get("/api/overview"));  // no plain HTTP on the TLS port
  s.stop();
  // A key that does not match is refused with the files named.
  ServerOptions bad = o;
  bad.tls_key = cert;
  DashboardServer b(bad, live, nullptr, sink, {});
  try {
    b.start();
    FAIL() << "started with a certificate as its key";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(cert), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(DashboardToken, IsCreatedPrivateAndRefusedWhenOthersCanReadIt) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("iwm-dash-token-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string f = (dir / "token").string();
  std::filesystem::remove(f);
  const std::string t = load_or_create_token(f);
  EXPECT_EQ(t.size(), 64u);
  struct stat st {};
  ASSERT_EQ(::stat(f.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  EXPECT_EQ(load_or_create_token(f), t);  // kept
  ::chmod(f.c_str(), 0644);
  EXPECT_THROW(load_or_create_token(f), std::runtime_error);
  EXPECT_TRUE(same_secret("abc", "abc"));
  EXPECT_FALSE(same_secret("abc", "abd"));
  EXPECT_FALSE(same_secret("abc", "abcd"));
  std::filesystem::remove_all(dir);
}

TEST(DashboardConfig, ListenIsParsedAndBadValuesNameTheKey) {
  std::string host;
  int port = 0;
  parse_listen("127.0.0.1:8080", "k", host, port);
  EXPECT_EQ(host, "127.0.0.1");
  EXPECT_EQ(port, 8080);
  parse_listen("[::1]:9000", "k", host, port);
  EXPECT_EQ(host, "::1");
  try {
    parse_listen("localhost", "dashboard.listen", host, port);
    FAIL();
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("dashboard.listen"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_listen("h:99999", "k", host, port), common::ConfigError);
  // The shipped section is the schema's defaults.
  const auto shipped = dashboard_schema().load_file(std::string(IWM_TEST_CONFIG_DIR) +
                                                    "/sections/dashboard.yaml");
  const auto defaults = dashboard_schema().defaults();
  for (const auto& spec : dashboard_schema().specs()) {
    EXPECT_TRUE(shipped.is_set(spec.key)) << "config/sections/dashboard.yaml lacks " << spec.key;
    switch (spec.type) {
      case common::ParamType::Double:
        EXPECT_EQ(shipped.get_double(spec.key), defaults.get_double(spec.key)) << spec.key;
        break;
      case common::ParamType::Int:
        EXPECT_EQ(shipped.get_int(spec.key), defaults.get_int(spec.key)) << spec.key;
        break;
      case common::ParamType::String:
        EXPECT_EQ(shipped.get_string(spec.key), defaults.get_string(spec.key)) << spec.key;
        break;
      case common::ParamType::Bool:
        EXPECT_EQ(shipped.get_bool(spec.key), defaults.get_bool(spec.key)) << spec.key;
        break;
      default:
        break;
    }
  }
}

}  // namespace
}  // namespace iwm::dashboard
