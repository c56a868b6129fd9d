#include "iwm/dds/participant.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <cstdlib>
#include <set>

#include "iwm/common/cli.hpp"
#include "iwm/common/log.hpp"

namespace iwm::dds {

using eprosima::fastdds::dds::DomainParticipantFactory;
using eprosima::fastrtps::types::ReturnCode_t;
namespace fdds = eprosima::fastdds::dds;

namespace {

/// The generated type support with deserialization that cannot throw. fastddsgen 2.3's
/// deserialize() catches only fastcdr's NotEnoughMemoryException; a payload with a bad
/// encapsulation header (BadParamException) or any other exception escaped into the DataReader
/// listener thread and terminated the service (found by tests/fuzz). A sample that does not
/// deserialize is dropped by Fast DDS instead.
class GuardedType : public fdds::TopicDataType {
 public:
  explicit GuardedType(fdds::TypeSupport inner) : inner_(std::move(inner)) {
    setName(inner_->getName());
    m_typeSize = inner_->m_typeSize;
    m_isGetKeyDefined = inner_->m_isGetKeyDefined;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    return inner_->serialize(data, payload);
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    try {
      return inner_->deserialize(payload, data);
    } catch (...) {
      return false;
    }
  }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return inner_->getSerializedSizeProvider(data);
  }
  // A bounded type (iwm/dds/topics.hpp: the camera streams) stays bounded, so Fast DDS may use
  // data-sharing for it.
  bool is_bounded() const override { return inner_->is_bounded(); }
  void* createData() override { return inner_->createData(); }
  void deleteData(void* data) override { inner_->deleteData(data); }
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5) override {
    return inner_->getKey(data, handle, force_md5);
  }

 private:
  fdds::TypeSupport inner_;
};

}  // namespace

std::string default_profile_file() {
  if (const char* env = std::getenv("IWM_DDS_PROFILE"); env != nullptr && *env != '\0') return env;
  return common::config_dir() + "/dds/loopback.xml";
}

std::string qos_profile_file() { return common::config_dir() + "/dds/qos.xml"; }

void load_profiles(const std::string& path) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  if (loaded.count(path) != 0) return;
  // Without this the factory does not know any profile, even one named by
  // FASTRTPS_DEFAULT_PROFILES_FILE (TOOLCHAIN.md).
  DomainParticipantFactory::get_instance()->load_profiles();
  if (DomainParticipantFactory::get_instance()->load_XML_profiles_file(path) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("cannot load Fast DDS XML profiles from '" + path + "'");
  }
  loaded.insert(path);
}


Participant::Participant(ParticipantOptions options) : options_(std::move(options)) {
  if (options_.profile_file.empty()) options_.profile_file = default_profile_file();
  load_profiles(qos_profile_file());
  load_profiles(options_.profile_file);

  auto* factory = DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  // A profile file may give one participant its own settings (a DDS Security identity, a
  // host-specific locator) under "<profile>.<name>", e.g. "iwm_participant.iwm_camera".
  const std::string specific = options_.participant_profile + "." + options_.name;
  if (factory->get_participant_qos_from_profile(specific, qos) == ReturnCode_t::RETCODE_OK) {
    options_.participant_profile = specific;
  } else if (factory->get_participant_qos_from_profile(options_.participant_profile, qos) !=
             ReturnCode_t::RETCODE_OK) {
    throw DdsError("participant profile '" + options_.participant_profile + "' not found in '" +
                   options_.profile_file + "'");
  }
  qos.name(options_.name);
  for (const auto& prop : qos.properties().properties()) {
    if (prop.name() == "dds.sec.auth.plugin" && !prop.value().empty()) secure_ = true;
  }
  // The listener only hears participant discovery (mask none: data and matching stay with
  // each reader's and writer's own listener).
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(options_.domain), qos,
                                             &discovery_, fdds::StatusMask::none());
  if (participant_ == nullptr) {
    throw DdsError("cannot create participant '" + options_.name + "' on domain " +
                   std::to_string(options_.domain) + " with profile '" +
                   options_.participant_profile + "'");
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    factory->delete_participant(participant_);
    throw DdsError("cannot create publisher/subscriber for participant '" + options_.name + "'");
  }
  IWM_LOG_DEBUG("dds_participant", "name={} domain={} file={} profile={}", options_.name,
                options_.domain, options_.profile_file, options_.participant_profile);
}

void Participant::Discovery::on_participant_discovery(
    fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
  using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
  std::lock_guard<std::mutex> lock(mutex);
  const auto& prefix = info.info.m_guid.guidPrefix;
  switch (info.status) {
    case Status::DISCOVERED_PARTICIPANT:
    case Status::CHANGED_QOS_PARTICIPANT:
      names[prefix] = info.info.m_participantName.to_string();
      break;
    default:  // removed, dropped, ignored
      names.erase(prefix);
      break;
  }
}

std::optional<std::string> Participant::participant_name(
    const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) const {
  std::lock_guard<std::mutex> lock(discovery_.mutex);
  const auto it = discovery_.names.find(prefix);
  if (it == discovery_.names.end()) return std::nullopt;
  return it->second;
}

std::vector<std::string> Participant::discovered_participants() const {
  std::lock_guard<std::mutex> lock(discovery_.mutex);
  std::vector<std::string> out;
  for (const auto& [prefix, name] : discovery_.names) out.push_back(name);
  return out;
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  participant_->set_listener(nullptr);
  // Writers and readers are owned by Writer/Reader objects, which must be destroyed first;
  // delete_contained_entities catches any left over.
  participant_->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic* Participant::topic(const std::string& name, fdds::TypeSupport type) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (participant_->find_type(type.get_type_name()).empty()) {
    // No TypeInformation/TypeObject in discovery: Fast DDS 2.9.1 segfaults in
    // PDP::check_and_notify_type_discovery on our received TypeObjects (every service died once
    // the graph's participants met), Cyclone DDS 0.10 rejects the TypeInformation parameter,
    // and the IDL is generated without type objects (idl/CMakeLists.txt).
    fdds::TypeSupport guarded(new GuardedType(type));
    guarded->auto_fill_type_information(false);
    guarded->auto_fill_type_object(false);
    if (guarded.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("cannot register type " + type.get_type_name());
    }
  }
  if (auto* desc = participant_->lookup_topicdescription(name)) {
    auto* existing = dynamic_cast<fdds::Topic*>(desc);
    if (existing == nullptr || existing->get_type_name() != type.get_type_name()) {
      throw DdsError("topic '" + name + "' exists with another type");
    }
    return existing;
  }
  auto* t = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw DdsError("cannot create topic '" + name + "'");
  return t;
}

}  // namespace iwm::dds
