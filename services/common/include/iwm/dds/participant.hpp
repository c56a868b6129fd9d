#pragma once
// A DomainParticipant made from an XML profile, owning every topic and entity created through
// it. Creation failures throw DdsError with context, as in the Fast DDS examples.

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/rtps/common/GuidPrefix_t.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>
#include <stdexcept>
#include <string>

namespace iwm::dds {

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ParticipantOptions {
  int domain = 0;
  std::string name = "iwm";          ///< participant name, shown by discovery tools
  std::string profile_file;          ///< empty: $IWM_DDS_PROFILE, else config/dds/loopback.xml
  /// Profile name; a profile "<participant_profile>.<name>" in the file takes precedence, so
  /// one file can give each service its own settings (for example a DDS Security identity).
  std::string participant_profile = "iwm_participant";
};

/// Resolves the default profile file path ($IWM_DDS_PROFILE, then config/dds/loopback.xml).
std::string default_profile_file();
/// The QoS class profiles, config/dds/qos.xml (always loaded).
std::string qos_profile_file();
/// Loads an XML profile file into the factory once per path; throws DdsError on failure.
void load_profiles(const std::string& path);

class Participant {
 public:
  explicit Participant(ParticipantOptions options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* get() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  const ParticipantOptions& options() const { return options_; }
  /// True when the participant's profile enables DDS Security (an authentication plugin).
  bool secure() const { return secure_; }

  /// Name of a remote participant discovered on the domain (nullopt when unknown or gone).
  /// Without DDS Security a name is what the participant says it is, not who it is.
  std::optional<std::string> participant_name(
      const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) const;
  /// Names of the remote participants discovered now (one entry per participant).
  std::vector<std::string> discovered_participants() const;

  /// Registers the type (once) and returns the topic of that name (created once).
  eprosima::fastdds::dds::Topic* topic(const std::string& name,
                                       eprosima::fastdds::dds::TypeSupport type);

 private:
  struct Discovery : eprosima::fastdds::dds::DomainParticipantListener {
    void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                  eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
    mutable std::mutex mutex;
    std::map<eprosima::fastrtps::rtps::GuidPrefix_t, std::string> names;
  };
  ParticipantOptions options_;
  bool secure_ = false;
  Discovery discovery_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
};

}  // namespace iwm::dds
