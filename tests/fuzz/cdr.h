#pragma once
// CDR bytes <-> generated message types, through the generated PubSubTypes as every ans reader registers them
// (dds/checked_type.h): the first four bytes are the encapsulation header (CDR_LE / CDR_BE).
#include <fastdds/rtps/common/SerializedPayload.h>

#include "dds/checked_type.h"

#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

namespace ans::fuzz {

template <typename PubSub, typename T>
bool from_cdr(std::span<const std::uint8_t> bytes, T& out) {
  dds::CheckedType<PubSub> type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  if (!bytes.empty()) std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  return type.deserialize(&payload, &out);
}

template <typename PubSub, typename T>
std::vector<std::uint8_t> to_cdr(const T& msg) {
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(const_cast<T*>(&msg))());
  type.serialize(const_cast<T*>(&msg), &payload);
  return {payload.data, payload.data + payload.length};
}

}  // namespace ans::fuzz
