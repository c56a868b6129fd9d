// The graph under DDS Security (deploy/security/make-pki.sh, one identity per service) on its
// own domain: a visit completes and is persisted, a read-only monitor sees the soil data, and
// four kinds of outsider are locked out: a participant without security, an impostor whose
// certificate another CA signed, a valid identity whose permissions another CA signed
// (forged), and a valid identity with valid permissions for container status only. Each
// outsider tries to read the soil surfaces and to publish a sample request and an irrigation
// command; a permitted participant publishes the same commands at the same time, and only
// those must be executed.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sqlite3.h>

#include <future>
#include <iostream>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "background_graph.hpp"
#include "graph_test_util.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/health.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm {
namespace {

namespace t = dds::topics;
namespace fs = std::filesystem;
// One domain per graph attempt (docs/testing.md: 223, 225, 226): a retry does not reuse the
// ports, and so the shared-memory port files, of the attempt before.
constexpr int kDomains[] = {223, 225, 226};
int g_domain = kDomains[0];  // of the attempt whose graph the tests run against

const std::string kSrc = IWM_SOURCE_DIR;
const std::string kBin = IWM_BINARY_DIR;
const fs::path kPki = IWM_SECURITY_DIR;  // tests/security/setup_pki.sh output

using testing::sql_count;

/// What the read-only monitor identity saw.
struct Seen {
  std::mutex mutex;
  std::map<std::string, msg::SoilSurface> surfaces;  // by container
  std::map<std::string, msg::SoilAssessment> assessments;
  std::map<std::string, msg::ContainerStatus> statuses;
  std::map<std::string, msg::SampleResult> results;  // by request id
  std::map<std::string, msg::IrrigationEvent> irrigations;  // by command id
  std::size_t count_assessments() {
    std::lock_guard<std::mutex> l(mutex);
    return assessments.size();
  }
  /// Every assessed container's soil surface seen too (its writer is another service's: a pair
  /// that can be the one Fast DDS left unmatched).
  bool surfaces_of_assessed() {
    std::lock_guard<std::mutex> l(mutex);
    for (const auto& [id, a] : assessments) {
      if (surfaces.count(id) == 0) return false;
    }
    return !assessments.empty();
  }
};

class SecureGraph : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    start_ = fs::file_time_type::clock::now();
    dir_ = fs::path(kBin) / "tests" / "security" / ("run-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    profile_ = (kPki / "pki" / "secure.xml").string();
    ASSERT_TRUE(fs::exists(profile_)) << "run the security.pki fixture first";
    // Fast DDS 2.9.1 under DDS Security now and then leaves a pair of participants or of
    // endpoints unmatched for good (docs/security.md: far less often since the governance
    // protects at the RTPS level, not per writer). A visit that fails, or whose assessment or
    // soil surface the monitor never gets, is retried on a fresh graph and monitor on another domain (at most
    // three attempts), and says so on stderr.
    constexpr int kAttempts = static_cast<int>(std::size(kDomains));
    for (int attempt = 1; attempt <= kAttempts; ++attempt) {
      g_domain = kDomains[attempt - 1];
      const fs::path run_dir = attempt == 1 ? dir_ : dir_ / ("retry-" + std::to_string(attempt));
      graph_ = std::make_unique<testing::BackgroundGraph>(kSrc, kBin, g_domain, profile_, run_dir);
      ASSERT_TRUE(graph_->wait_ready(std::chrono::seconds(120))) << graph_->output();
      make_monitor();
      db_ = (run_dir / "iwm.db").string();
      const std::string cmd = "timeout 100 " + kBin + "/services/scheduler/iwm_scheduler --domain " +
                              std::to_string(g_domain) + " --config " + kSrc +
                              "/config/iwm.yaml --profile " + profile_ + " --database " + db_ +
                              " --visits 1";
      visit_rc_ = testing::run_command(cmd, &visit_out_);
      if (visit_rc_ == dds::kWatchdogExitCode) {
        // Its watchdog found a pair that never matched: started again on a fresh participant,
        // as systemd would, it resumes the visit from its database.
        std::string again;
        visit_rc_ = testing::run_command(cmd, &again);
        visit_out_ += "\n(the scheduler asked for a restart, status 75: run again)\n" + again;
      }
      if (visit_rc_ == 0) {
        // The scheduler waited for the monitor's acknowledgement before it exited; a monitor
        // without the assessment was never matched with the scheduler.
        const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(3);
        while (!seen_->surfaces_of_assessed() && std::chrono::steady_clock::now() < until) {
          std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        if (seen_->surfaces_of_assessed()) break;
        visit_out_ += seen_->count_assessments() == 0
                          ? "\n(the visit completed but the monitor received no assessment: the "
                            "scheduler/monitor pair was not matched)"
                          : "\n(the visit completed but the monitor received no soil surface: "
                            "the soil_surface/monitor pair was not matched)";
        if (attempt == kAttempts) break;  // VisitCompletesAndIsPersisted reports it
      }
      std::cerr << "security: visit attempt " << attempt << " failed (logs in " << run_dir
                << "):\n" << visit_out_ << "\n" << graph_->diagnostics() << std::endl;
      if (attempt < kAttempts) graph_->stop();
    }
  }

  /// A fresh read-only monitor participant with its readers (one per graph attempt: a pair
  /// that Fast DDS left unmatched stays unmatched for the participant's life).
  static void make_monitor() {
    drop_monitor();
    monitor_ = std::make_unique<dds::Participant>(
        dds::ParticipantOptions{g_domain, "iwm_monitor", profile_});
    seen_ = std::make_unique<Seen>();
    Seen* s = seen_.get();
    surface_r_ = std::make_unique<dds::Reader<msg::SoilSurface>>(
        *monitor_, t::kSoilSurface, [s](const msg::SoilSurface& m) {
          std::lock_guard<std::mutex> l(s->mutex);
          s->surfaces[m.container_id()] = m;
        });
    assessment_r_ = std::make_unique<dds::Reader<msg::SoilAssessment>>(
        *monitor_, t::kSoilAssessment, [s](const msg::SoilAssessment& m) {
          std::lock_guard<std::mutex> l(s->mutex);
          s->assessments[m.container_id()] = m;
        });
    status_r_ = std::make_unique<dds::Reader<msg::ContainerStatus>>(
        *monitor_, t::kContainerStatus, [s](const msg::ContainerStatus& m) {
          std::lock_guard<std::mutex> l(s->mutex);
          s->statuses[m.container_id()] = m;
        });
    result_r_ = std::make_unique<dds::Reader<msg::SampleResult>>(
        *monitor_, t::kSampleResult, [s](const msg::SampleResult& m) {
          std::lock_guard<std::mutex> l(s->mutex);
          s->results[m.request_id()] = m;
        });
    irrigation_r_ = std::make_unique<dds::Reader<msg::IrrigationEvent>>(
        *monitor_, t::kIrrigationEvent, [s](const msg::IrrigationEvent& m) {
          std::lock_guard<std::mutex> l(s->mutex);
          s->irrigations[m.command_id()] = m;
        });
  }

  static void drop_monitor() {
    surface_r_.reset();
    assessment_r_.reset();
    status_r_.reset();
    result_r_.reset();
    irrigation_r_.reset();
    monitor_.reset();
  }

  static void TearDownTestSuite() {
    drop_monitor();
    if (graph_) {
      graph_->stop();
      // Logs stay in dir_ for a failed run; a passing run leaves nothing behind.
      if (!::testing::UnitTest::GetInstance()->Failed()) fs::remove_all(dir_);
    }
    graph_.reset();
  }

  static fs::file_time_type start_;
  static fs::path dir_;
  static std::string profile_;
  static std::string db_;
  static int visit_rc_;
  static std::string visit_out_;
  static std::unique_ptr<testing::BackgroundGraph> graph_;
  static std::unique_ptr<dds::Participant> monitor_;
  static std::unique_ptr<Seen> seen_;
  static std::unique_ptr<dds::Reader<msg::SoilSurface>> surface_r_;
  static std::unique_ptr<dds::Reader<msg::SoilAssessment>> assessment_r_;
  static std::unique_ptr<dds::Reader<msg::ContainerStatus>> status_r_;
  static std::unique_ptr<dds::Reader<msg::SampleResult>> result_r_;
  static std::unique_ptr<dds::Reader<msg::IrrigationEvent>> irrigation_r_;
};

fs::file_time_type SecureGraph::start_;
fs::path SecureGraph::dir_;
std::string SecureGraph::profile_;
std::string SecureGraph::db_;
int SecureGraph::visit_rc_ = -1;
std::string SecureGraph::visit_out_;
std::unique_ptr<testing::BackgroundGraph> SecureGraph::graph_;
std::unique_ptr<dds::Participant> SecureGraph::monitor_;
std::unique_ptr<Seen> SecureGraph::seen_;
std::unique_ptr<dds::Reader<msg::SoilSurface>> SecureGraph::surface_r_;
std::unique_ptr<dds::Reader<msg::SoilAssessment>> SecureGraph::assessment_r_;
std::unique_ptr<dds::Reader<msg::ContainerStatus>> SecureGraph::status_r_;
std::unique_ptr<dds::Reader<msg::SampleResult>> SecureGraph::result_r_;
std::unique_ptr<dds::Reader<msg::IrrigationEvent>> SecureGraph::irrigation_r_;

TEST_F(SecureGraph, VisitCompletesAndIsPersisted) {
  ASSERT_EQ(visit_rc_, 0) << visit_out_;
  EXPECT_NE(visit_out_.find("visit completed"), std::string::npos) << visit_out_;

  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db_.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  EXPECT_EQ(sql_count(db, "SELECT COUNT(*) FROM visits WHERE status='completed'"), 1);
  EXPECT_EQ(sql_count(db, "SELECT COUNT(*) FROM measurements WHERE kind='soil_surface' AND status='ok'"), 1);
  EXPECT_EQ(sql_count(db, "SELECT COUNT(*) FROM measurements WHERE kind='sample' AND status='ok'"), 1);
  EXPECT_EQ(sql_count(db, "SELECT COUNT(*) FROM measurements WHERE kind='probe'"), 1);
  EXPECT_EQ(sql_count(db, "SELECT COUNT(*) FROM assessments"), 1);
  EXPECT_GE(sql_count(db, "SELECT COUNT(*) FROM missions WHERE state='succeeded'"), 2);
  EXPECT_EQ(sql_count(db, "SELECT COUNT(*) FROM missions WHERE state!='succeeded'"), 0);
  sqlite3_close(db);

  // The read-only monitor identity got the soil data the visit produced, decrypted.
  std::lock_guard<std::mutex> l(seen_->mutex);
  ASSERT_EQ(seen_->assessments.size(), 1u);
  const auto& a = seen_->assessments.begin()->second;
  EXPECT_GE(a.available_water_pct(), 0.0);
  EXPECT_LE(a.available_water_pct(), 100.0);
  ASSERT_EQ(seen_->surfaces.count(a.container_id()), 1u);
  const auto& s = seen_->surfaces.at(a.container_id());
  EXPECT_EQ(s.status(), "ok") << s.reason();
  EXPECT_GT(s.inliers(), 100u);
  EXPECT_NEAR(s.center().y(), 0.55, 0.05);
  EXPECT_EQ(seen_->statuses.size(), 4u);
  EXPECT_EQ(seen_->statuses[a.container_id()].visits(), 1u);
}

// Data-sharing would hand clouds and images over in plaintext shared memory, outside the
// encrypted RTPS messages: under DDS Security no writer or reader of this graph may create a
// data-sharing segment (security.graph runs serially, so any segment made since the suite
// started is the graph's).
TEST_F(SecureGraph, CameraStreamsDoNotBypassEncryption) {
  ASSERT_EQ(visit_rc_, 0) << visit_out_;
  std::vector<std::string> segments;
  for (const auto& e : fs::directory_iterator("/dev/shm")) {
    const std::string name = e.path().filename().string();
    std::error_code ec;
    const auto t = fs::last_write_time(e.path(), ec);
    if (name.rfind("fast_datasharing_", 0) == 0 && !ec && t >= start_) segments.push_back(name);
  }
  EXPECT_TRUE(segments.empty()) << segments.size() << " data-sharing segments, e.g. "
                                << (segments.empty() ? "" : segments.front());
}

struct Outsider {
  std::string what;
  std::string profile;
  std::string name;
  std::string tag;
  std::FILE* pipe = nullptr;
  nlohmann::json report;
};

/// The outsider tool's command line: 12 s of trying, a JSON report on stdout.
std::string outsider_command(const Outsider& o) {
  return kBin + "/tests/security/iwm_security_intruder --domain " + std::to_string(g_domain) +
         " --profile " + o.profile + " --name " + o.name + " --tag " + o.tag + " --window 12";
}

/// Fast DDS logs to stdout too: the report is the last line that is a JSON object.
nlohmann::json last_json_line(const std::string& out) {
  std::string last;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty() && line.front() == '{') last = line;
  }
  return nlohmann::json::parse(last, nullptr, false);
}

TEST_F(SecureGraph, OutsidersCannotReadSoilDataNorCommand) {
  ASSERT_EQ(visit_rc_, 0) << visit_out_;
  std::vector<Outsider> outsiders = {
      {"no security", kSrc + "/config/dds/loopback.xml", "iwm_plain", "plain", nullptr, {}},
      {"certificate of another CA", (kPki / "rogue" / "secure.xml").string(), "iwm_scheduler",
       "impostor", nullptr, {}},
      {"forged permissions", (kPki / "forger" / "secure.xml").string(), "iwm_forger", "forger",
       nullptr, {}},
      {"not permitted on the topics", profile_, "iwm_intruder", "intruder", nullptr, {}},
  };
  for (auto& o : outsiders) {
    const std::string cmd = outsider_command(o) + " 2>" + (dir_ / (o.tag + ".err")).string();
    o.pipe = ::popen(cmd.c_str(), "r");
    ASSERT_NE(o.pipe, nullptr);
  }

  // Meanwhile a permitted publisher (the scheduler's identity) sends the same commands and a
  // container status the status-only intruder may read.
  msg::SampleRequest r;
  r.request_id("control-sample");
  r.container_id("pepper-01");
  r.target().x(std::numeric_limits<double>::quiet_NaN());  // as the outsiders': answered at once
  r.target().y(0.55);
  r.surface_normal().z(1.0);
  r.force_n(10.0);
  r.max_depth_m(0.03);
  r.hold_s(1.0);
  msg::IrrigationCommand c;
  c.command_id("control-irrigation");
  c.container_id("pepper-01");
  c.volume_l(0.25);
  c.ugv_id("ugv1");
  msg::ContainerStatus st;
  st.container_id("pepper-01");
  st.location("slot");
  st.visits(1);
  // Fast DDS 2.9.1 can leave a secure pair unmatched for good (docs/security.md): a control
  // publisher whose commands never match the arm or the UGV gets one more try with a new
  // participant, and says so.
  struct Control {
    explicit Control(const std::string& profile)
        : participant(dds::ParticipantOptions{g_domain, "iwm_scheduler", profile}),
          sample(participant, t::kSampleRequest),
          irrigation(participant, t::kIrrigationCommand),
          status(participant, t::kContainerStatus) {}
    dds::Participant participant;
    dds::Writer<msg::SampleRequest> sample;
    dds::Writer<msg::IrrigationCommand> irrigation;
    dds::Writer<msg::ContainerStatus> status;
  };
  auto control = std::make_unique<Control>(profile_);
  auto matched = [&] {
    return control->sample.wait_for_matched(1, std::chrono::seconds(20)) &&
           control->irrigation.wait_for_matched(1, std::chrono::seconds(20));
  };
  if (!matched()) {
    std::cerr << "security: the control publisher matched no arm or UGV within 20 s; trying a new "
                 "participant once more"
              << std::endl;
    control.reset();
    control = std::make_unique<Control>(profile_);
    ASSERT_TRUE(matched()) << "the control publisher matched no arm or UGV, twice";
  }
  auto& sample_w = control->sample;
  auto& irrigation_w = control->irrigation;
  auto& status_w = control->status;
  EXPECT_TRUE(status_w.write(st));
  // A secure writer can see the match before the reader holds its keys, and a command written in
  // that gap was lost (seen once: neither the arm nor the UGV logged it). The scheduler re-sends a
  // command with the same id until it is answered; so does this control publisher (the services
  // execute an id once).
  const auto resend_until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  for (;;) {
    const bool sample_answered =
        graph_->log("arm").find("request=control-sample") != std::string::npos;
    const bool irrigation_answered =
        graph_->log("ugv").find("command=control-irrigation") != std::string::npos;
    if (!sample_answered) {
      EXPECT_TRUE(sample_w.write(r));
    }
    if (!irrigation_answered) {
      EXPECT_TRUE(irrigation_w.write(c));
    }
    if ((sample_answered && irrigation_answered) ||
        std::chrono::steady_clock::now() > resend_until) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }

  for (auto& o : outsiders) {
    std::string out;
    char buf[8192];
    while (std::fgets(buf, sizeof buf, o.pipe) != nullptr) out += buf;
    const int rc = ::pclose(o.pipe);
    if (rc != 0) {
      // Seen once: the forged-permissions outsider aborted inside Fast DDS 2.9.1 (assertion in
      // StatelessWriter::matched_reader_add) while the graph was rejecting it. The outsider's own
      // crash proves nothing either way, so it gets one more try; what it managed is then
      // checked as for the others (the soil surfaces and commands are transient local, so a
      // second try would still read or deliver them if it could).
      std::cerr << "security: outsider '" << o.what << "' exited with status " << rc << ":\n"
                << out << testing::read_text(dir_ / (o.tag + ".err")) << "trying it once more"
                << std::endl;
      ASSERT_EQ(testing::run_command(outsider_command(o), &out), 0) << o.what << ": " << out;
    }
    o.report = last_json_line(out);
    ASSERT_FALSE(o.report.is_discarded()) << o.what << ": " << out;
  }

  // The permitted commands were executed (the arm and the UGV logged them), so the outsiders'
  // were really tried. Wait for that, a bounded time.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  for (;;) {
    if (graph_->log("arm").find("request=control-sample") != std::string::npos &&
        graph_->log("ugv").find("command=control-irrigation") != std::string::npos) {
      break;
    }
    if (std::chrono::steady_clock::now() > deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::lock_guard<std::mutex> l(seen_->mutex);
  std::string irrigations_seen;
  for (const auto& [id, e] : seen_->irrigations) irrigations_seen += " " + id + "=" + e.status();
  SCOPED_TRACE("irrigation events the monitor saw:" + irrigations_seen + "\nugv log:\n" +
               graph_->log("ugv"));
  // Evidence from the executors themselves. Whether the monitor also received their answers
  // depends on the arm/UGV -> monitor match, which Fast DDS 2.9.1 under security left out once
  // (docs/security.md): reported, not required.
  ASSERT_NE(graph_->log("arm").find("request=control-sample"), std::string::npos)
      << graph_->log("arm");
  ASSERT_NE(graph_->log("ugv").find("command=control-irrigation"), std::string::npos);
  if (seen_->results.count("control-sample") == 1) {
    EXPECT_EQ(seen_->results["control-sample"].status(), "rejected");
  } else {
    std::cerr << "security: the monitor did not receive the arm's answer to control-sample"
              << std::endl;
  }

  for (const auto& o : outsiders) {
    SCOPED_TRACE(o.what + ": " + o.report.dump());
    ASSERT_TRUE(o.report.value("participant", false));
    EXPECT_EQ(o.report.value("surfaces", -1), 0);
    EXPECT_EQ(o.report.value("surface_matched", -1), 0);
    EXPECT_EQ(o.report.value("sample_matched", -1), 0);
    EXPECT_EQ(o.report.value("irrigation_matched", -1), 0);
    EXPECT_EQ(seen_->results.count(o.tag + "-sample"), 0u);
    EXPECT_EQ(seen_->irrigations.count(o.tag + "-irrigation"), 0u);
    EXPECT_EQ(graph_->log("arm").find(o.tag + "-sample"), std::string::npos);
    EXPECT_EQ(graph_->log("ugv").find(o.tag + "-irrigation"), std::string::npos);
  }
  // The identity that is valid but permitted only container status: its own participant
  // refuses the other endpoints, and what it is permitted works. That positive control needs
  // its pair with the control publisher matched; one that Fast DDS left unmatched (seen about
  // once in ten runs, and in the CI run of 23 Dec 21:11 twice in a row with the same control
  // participant) gets up to two more tries, each with a new intruder participant and a new
  // status publisher that writes the status throughout the intruder's window, and says so.
  for (int retry = 1; retry <= 2; ++retry) {
    Outsider& o = outsiders.back();
    if (!o.report.value("status_reader", false) || o.report.value("statuses", 0) > 0) break;
    std::cerr << "security: the status-only intruder received no status (status_matched "
              << o.report.value("status_matched", -1) << "); trying it again with new "
              << "participants (" << retry << " of 2)" << std::endl;
    dds::Participant publisher(dds::ParticipantOptions{g_domain, "iwm_scheduler", profile_});
    dds::Writer<msg::ContainerStatus> writer(publisher, t::kContainerStatus);
    auto run = std::async(std::launch::async, [&o] {
      std::string out;
      const int rc = testing::run_command(outsider_command(o), &out);
      return std::make_pair(rc, out);
    });
    while (run.wait_for(std::chrono::milliseconds(500)) != std::future_status::ready) {
      EXPECT_TRUE(writer.write(st));
    }
    const auto [rc, out] = run.get();
    ASSERT_EQ(rc, 0) << out;
    o.report = last_json_line(out);
    ASSERT_FALSE(o.report.is_discarded()) << out;
  }
  const auto& intruder = outsiders.back().report;
  SCOPED_TRACE("intruder: " + intruder.dump());
  EXPECT_FALSE(intruder.value("surface_reader", true));
  EXPECT_FALSE(intruder.value("sample_writer", true));
  EXPECT_FALSE(intruder.value("irrigation_writer", true));
  EXPECT_TRUE(intruder.value("status_reader", false));
  EXPECT_GE(intruder.value("statuses", 0), 1);
  // The others created their endpoints locally; the graph refused to match them.
  for (std::size_t i = 0; i + 1 < outsiders.size(); ++i) {
    EXPECT_TRUE(outsiders[i].report.value("surface_reader", false)) << outsiders[i].what;
    EXPECT_TRUE(outsiders[i].report.value("irrigation_writer", false)) << outsiders[i].what;
    EXPECT_EQ(outsiders[i].report.value("statuses", -1), 0) << outsiders[i].what;
  }
}

}  // namespace
}  // namespace iwm
