#pragma once
// The probe service on DDS: subscribes ProbeRequest and SimTruth, reads on a worker thread
// (never in the DDS listener) and publishes ProbeReading keyed by container. A repeated
// request_id republishes the stored reading instead of reading again.

#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/probe/probe.hpp"

namespace iwm::probe {

class ProbeNode {
 public:
  /// Creates the entities (throws DdsError) and starts the worker. `registry` gives the texture
  /// of containers the greenhouse config knows (the iio backend needs it; with the sim backend
  /// SimTruth's texture wins and a container without SimTruth is rejected).
  ProbeNode(dds::Participant& participant, ProbeConfig config,
            std::map<std::string, Texture> registry = {});
  ~ProbeNode();
  ProbeNode(const ProbeNode&) = delete;
  ProbeNode& operator=(const ProbeNode&) = delete;

  void stop();
  std::size_t readings_published() const;

 private:
  void on_truth(const msg::SimTruth& t);
  void on_request(const msg::ProbeRequest& r);
  void worker();
  msg::ProbeReading handle(const msg::ProbeRequest& r);
  msg::ProbeReading rejected(const msg::ProbeRequest& r, const std::string& reason);

  ProbeConfig config_;
  std::unique_ptr<ProbeBackend> backend_;
  SimProbeBackend* sim_ = nullptr;  // backend_ when it is the simulation
  ProbeReader reader_;
  std::map<std::string, Texture> registry_;
  std::uint64_t seq_ = 0;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<msg::ProbeRequest> queue_;
  std::map<std::string, Texture> textures_;        // container -> texture (SimTruth)
  std::map<std::string, msg::ProbeReading> done_;  // request_id -> reading
  bool stop_ = false;
  std::size_t published_ = 0;

  dds::Writer<msg::ProbeReading> writer_;
  std::unique_ptr<dds::Reader<msg::SimTruth>> truth_reader_;
  std::unique_ptr<dds::Reader<msg::ProbeRequest>> request_reader_;
  std::thread thread_;
};

}  // namespace iwm::probe
