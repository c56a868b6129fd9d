#pragma once
// A sample as the bytes DDS puts on the wire (CDR, with its encapsulation header) and back:
// what the command ledger stores as a command's answer, so that a repeat is given the very
// sample that was published (same header, same seq).

#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>

#include "iwm/dds/topics.hpp"

namespace iwm::dds {

template <class T>
std::string to_cdr(const T& sample) {
  typename PubSubOf<T>::type ps;
  auto* data = const_cast<T*>(&sample);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(ps.getSerializedSizeProvider(data)());
  if (!ps.serialize(data, &payload)) return {};
  return std::string(reinterpret_cast<const char*>(payload.data), payload.length);
}

/// nullopt when the bytes are not a T (empty, truncated, another type).
template <class T>
std::optional<T> from_cdr(const std::string& bytes) {
  if (bytes.empty()) return std::nullopt;
  typename PubSubOf<T>::type ps;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  T out;
  try {
    if (!ps.deserialize(&payload, &out)) return std::nullopt;
  } catch (...) {  // fastcdr throws NotEnoughMemoryException on truncated input
    return std::nullopt;
  }
  return out;
}

/// What a command asks, for the command ledger: a hash (FNV-1a, 16 hex digits) of the
/// sample's CDR with its header cleared (a resend carries a new stamp and seq, not a new ask).
template <class T>
std::string signature_of(T sample) {
  sample.header(::iwm::msg::Header{});
  const std::string bytes = to_cdr(sample);
  std::uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char out[17];
  std::snprintf(out, sizeof(out), "%016llx", static_cast<unsigned long long>(h));
  return out;
}

}  // namespace iwm::dds
