#pragma once
// Raw bytes on a topic under a generated type's name: what a broken or hostile publisher sends. The bytes are the
// sample's whole serialized payload (encapsulation header included), written as they are.
#include <fastdds/dds/topic/TopicDataType.hpp>

#include <cstdint>
#include <cstring>
#include <functional>
#include <vector>

namespace ans::test {

struct RawSample {
  std::vector<std::uint8_t> bytes;
};

template <typename PubSub>
class RawType : public eprosima::fastdds::dds::TopicDataType {
 public:
  using type = RawSample;
  RawType() {
    setName(PubSub().getName());
    m_typeSize = 4096;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* p) override {
    const auto& b = static_cast<RawSample*>(data)->bytes;
    if (b.size() > p->max_size) return false;
    std::memcpy(p->data, b.data(), b.size());
    p->length = static_cast<std::uint32_t>(b.size());
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t*, void*) override { return false; }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size()); };
  }
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

// The CDR payload of a generated message.
template <typename PubSub, typename Msg>
RawSample serialized(const Msg& msg) {
  PubSub codec;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(codec.getSerializedSizeProvider(const_cast<Msg*>(&msg))());
  codec.serialize(const_cast<Msg*>(&msg), &payload);
  return {{payload.data, payload.data + payload.length}};
}

// The offset of the first byte where two serialized samples differ (e.g. of a bool set one way and the other, to
// find that field's byte without hard-coding the layout); SIZE_MAX when none does.
inline std::size_t first_difference(const RawSample& a, const RawSample& b) {
  for (std::size_t i = 0; i < a.bytes.size() && i < b.bytes.size(); ++i)
    if (a.bytes[i] != b.bytes[i]) return i;
  return static_cast<std::size_t>(-1);
}

}  // namespace ans::test
