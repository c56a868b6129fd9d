// One participant that tries what an attacker on the greenhouse network would: read the soil
// surfaces, publish a sample request and an irrigation command, read container status. It
// reports what the middleware let it do as one JSON line on stdout; the security test decides
// whether that was right. Each identity runs in its own process: their XML files define the
// same profile and transport names.
//
//   iwm_security_intruder --domain N --profile FILE --name NAME --tag T [--window S]
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <iostream>
#include <limits>
#include <memory>
#include <thread>

#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/topics.hpp"

namespace t = iwm::dds::topics;

int main(int argc, char** argv) {
  CLI::App app("Tries to read soil data and publish commands on a (secure) iwm domain");
  int domain = 0;
  std::string profile;
  std::string name;
  std::string tag;
  double window_s = 10.0;
  app.add_option("--domain", domain)->required()->check(CLI::Range(0, 232));
  app.add_option("--profile", profile)->required()->check(CLI::ExistingFile);
  app.add_option("--name", name)->required();
  app.add_option("--tag", tag, "prefix of the command ids it publishes")->required();
  app.add_option("--window", window_s, "seconds to listen")->check(CLI::Range(0.5, 120.0));
  CLI11_PARSE(app, argc, argv);

  nlohmann::json report{{"name", name}, {"profile", profile}};
  std::unique_ptr<iwm::dds::Participant> p;
  try {
    p = std::make_unique<iwm::dds::Participant>(
        iwm::dds::ParticipantOptions{domain, name, profile});
    report["participant"] = true;
  } catch (const std::exception& e) {
    report["participant"] = false;
    report["error"] = e.what();
    std::cout << report.dump() << std::endl;
    return 0;
  }

  // Each endpoint is tried on its own: access control refuses them one by one.
  std::unique_ptr<iwm::dds::Reader<iwm::msg::SoilSurface>> surfaces;
  std::unique_ptr<iwm::dds::Reader<iwm::msg::ContainerStatus>> statuses;
  std::unique_ptr<iwm::dds::Writer<iwm::msg::SampleRequest>> sample_w;
  std::unique_ptr<iwm::dds::Writer<iwm::msg::IrrigationCommand>> irrigation_w;
  auto attempt = [&](const char* key, auto&& make) {
    try {
      make();
      report[key] = true;
    } catch (const std::exception& e) {
      report[key] = false;
      report[std::string(key) + "_error"] = e.what();
    }
  };
  attempt("surface_reader", [&] {
    surfaces = std::make_unique<iwm::dds::Reader<iwm::msg::SoilSurface>>(*p, t::kSoilSurface);
  });
  attempt("status_reader", [&] {
    statuses = std::make_unique<iwm::dds::Reader<iwm::msg::ContainerStatus>>(*p, t::kContainerStatus);
  });
  attempt("sample_writer", [&] {
    sample_w = std::make_unique<iwm::dds::Writer<iwm::msg::SampleRequest>>(*p, t::kSampleRequest);
  });
  attempt("irrigation_writer", [&] {
    irrigation_w =
        std::make_unique<iwm::dds::Writer<iwm::msg::IrrigationCommand>>(*p, t::kIrrigationCommand);
  });

  // The commands are transient local: a match made at any time during the window delivers them.
  if (sample_w) {
    iwm::msg::SampleRequest r;
    r.request_id(tag + "-sample");
    r.container_id("pepper-01");
    // A NaN target: the arm answers it at once with a "rejected" result, so a request that got
    // through would show within the window.
    r.target().x(std::numeric_limits<double>::quiet_NaN());
    r.target().y(0.55);
    r.target().z(0.12);
    r.surface_normal().z(1.0);
    r.force_n(10.0);
    r.max_depth_m(0.03);
    r.hold_s(1.0);
    report["sample_written"] = sample_w->write(r);
  }
  if (irrigation_w) {
    iwm::msg::IrrigationCommand c;
    c.command_id(tag + "-irrigation");
    c.container_id("pepper-01");
    c.volume_l(0.25);
    c.ugv_id("ugv1");
    report["irrigation_written"] = irrigation_w->write(c);
  }

  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(window_s);
  std::size_t surface_matched = 0, status_matched = 0, sample_matched = 0, irrigation_matched = 0;
  while (std::chrono::steady_clock::now() < until) {
    if (surfaces) surface_matched = std::max(surface_matched, surfaces->matched());
    if (statuses) status_matched = std::max(status_matched, statuses->matched());
    if (sample_w) sample_matched = std::max(sample_matched, sample_w->matched());
    if (irrigation_w) irrigation_matched = std::max(irrigation_matched, irrigation_w->matched());
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  report["surfaces"] = surfaces ? surfaces->take().size() : 0;
  report["surface_matched"] = surface_matched;
  report["statuses"] = statuses ? statuses->take().size() : 0;
  report["status_matched"] = status_matched;
  report["sample_matched"] = sample_matched;
  report["irrigation_matched"] = irrigation_matched;
  std::cout << report.dump() << std::endl;
  return 0;
}
