#pragma once
// The probe service on DDS: subscribes ProbeRequest (and SimTruth, with the simulated backend
// only), reads through the configured backend (sim, iio, serial) on a worker thread
// (never in the DDS listener) and publishes ProbeReading keyed by container. A repeated
// request_id (same container, depth and window) republishes the stored reading instead of
// reading again, also after a restart: executed requests live in the command ledger
// (iwm/common/ledger.hpp, SQLite); an id reused for another request is rejected.

#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/health.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/probe/probe.hpp"
#include "iwm/probe/sim_soil_feed.hpp"
#include "iwm/common/ledger.hpp"

namespace iwm::probe {

class ProbeNode {
 public:
  /// Creates the entities (throws DdsError) and starts the worker; throws std::runtime_error
  /// with the reason when the configured backend cannot start (no port, silent device).
  /// `registry` gives the texture of containers the greenhouse config knows (the device
  /// backends need it; with the sim backend SimTruth's texture wins and a container without
  /// SimTruth is rejected).
  ProbeNode(dds::Participant& participant, ProbeConfig config,
            std::map<std::string, Texture> registry = {});
  ~ProbeNode();
  ProbeNode(const ProbeNode&) = delete;
  ProbeNode& operator=(const ProbeNode&) = delete;

  void stop();
  std::size_t readings_published() const;
  /// Readings actually taken (not republished from the store).
  std::size_t readings_executed() const;
  /// The ledger's file (":memory:" when persistence is off or the file could not be opened).
  const std::string& state_path() const { return ledger_->path(); }
  common::LedgerStats ledger_stats() const { return ledger_->stats(); }
  /// True when the health watchdog asked for a restart (main exits non-zero).
  bool restart_requested() const { return restart_.load(); }

 private:
  void on_request(const msg::ProbeRequest& r);
  void worker();
  msg::ProbeReading handle(const msg::ProbeRequest& r);
  msg::ProbeReading rejected(const msg::ProbeRequest& r, const std::string& reason);
  /// The reading to publish for `r`: the stored one of a repeat, or a new one; `executed`
  /// tells which; `stale`: a repeat of a reading that is no longer its container's latest
  /// (not to be published again).
  msg::ProbeReading answer(const msg::ProbeRequest& r, bool& executed, bool& stale);

  ProbeConfig config_;
  std::unique_ptr<ProbeBackend> backend_;
  ProbeReader reader_;
  std::map<std::string, Texture> registry_;
  std::uint64_t seq_ = 0;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<msg::ProbeRequest> queue_;
  std::unique_ptr<common::CommandLedger> ledger_;
  bool stop_ = false;
  std::size_t published_ = 0;
  std::size_t executed_ = 0;

  dds::Writer<msg::ProbeReading> writer_;
  std::unique_ptr<SimSoilFeed> sim_feed_;  // the sim backend's truth per container, else null
  std::unique_ptr<dds::Reader<msg::ProbeRequest>> request_reader_;
  std::unique_ptr<dds::HealthReporter> health_;  // after the endpoints it watches
  std::atomic<std::uint64_t> rejects_{0};
  std::atomic<bool> restart_{false};
  std::thread thread_;
};

}  // namespace iwm::probe
