#pragma once
// The QoS classes of the graph. Each is an XML data_writer/data_reader profile in
// config/dds/*.xml ("iwm_<class>_writer", "iwm_<class>_reader"); these functions read them
// from the loaded profiles and throw DdsError when a profile is missing.
//
//   sensor : best effort, volatile, keep last (depth 1-5)      arm state, feedback
//   stream : best effort, volatile, keep last 2, bounded pool   camera clouds and images: bounded
//            types, so between processes of one host Fast DDS delivers them by data-sharing
//   state  : reliable, transient local, keep last 1 per key    soil surface, assessments, status
//   command: reliable, transient local, keep last per key      requests, missions (ids dedupe)
//   event  : reliable, transient local, keep last per key      results, readings, events

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <string>

namespace iwm::dds {

enum class QosClass { Sensor, Stream, State, Command, Event };

class Participant;

const char* qos_class_name(QosClass c);
/// Name of the XML profile of the class: "iwm_<class>_writer" / "iwm_<class>_reader".
std::string writer_profile_name(QosClass c);
std::string reader_profile_name(QosClass c);
eprosima::fastdds::dds::DataWriterQos writer_qos(const Participant& p, QosClass c);
eprosima::fastdds::dds::DataReaderQos reader_qos(const Participant& p, QosClass c);

}  // namespace iwm::dds
