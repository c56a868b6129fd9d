#include "iwm/dds/qos.hpp"

#include "iwm/dds/participant.hpp"

namespace iwm::dds {

using eprosima::fastrtps::types::ReturnCode_t;

const char* qos_class_name(QosClass c) {
  switch (c) {
    case QosClass::Sensor: return "sensor";
    case QosClass::Stream: return "stream";
    case QosClass::State: return "state";
    case QosClass::Command: return "command";
    case QosClass::Event: return "event";
  }
  return "?";
}

std::string writer_profile_name(QosClass c) { return std::string("iwm_") + qos_class_name(c) + "_writer"; }
std::string reader_profile_name(QosClass c) { return std::string("iwm_") + qos_class_name(c) + "_reader"; }

eprosima::fastdds::dds::DataWriterQos writer_qos(const Participant& p, QosClass c) {
  eprosima::fastdds::dds::DataWriterQos qos;
  if (p.publisher()->get_datawriter_qos_from_profile(writer_profile_name(c), qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw DdsError("data_writer profile '" + writer_profile_name(c) + "' not found (" +
                   qos_profile_file() + ")");
  }
  // Data-sharing hands samples over in shared memory, outside the RTPS messages that DDS
  // Security encrypts: a secure participant sends everything through its transports.
  if (p.secure()) qos.data_sharing().off();
  return qos;
}

eprosima::fastdds::dds::DataReaderQos reader_qos(const Participant& p, QosClass c) {
  eprosima::fastdds::dds::DataReaderQos qos;
  if (p.subscriber()->get_datareader_qos_from_profile(reader_profile_name(c), qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw DdsError("data_reader profile '" + reader_profile_name(c) + "' not found (" +
                   qos_profile_file() + ")");
  }
  if (p.secure()) qos.data_sharing().off();
  return qos;
}

}  // namespace iwm::dds
