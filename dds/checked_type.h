#pragma once
// A fastddsgen PubSubType whose deserialize() cannot throw. The generated code catches only fastcdr's
// NotEnoughMemoryException; any other CDR error of a malformed sample (a bad encapsulation header, a boolean that
// is not 0 or 1: BadParamException) escaped from DataReader::take_next_sample, and since the sample then stays in
// the reader's history, every later take threw again: one bad publisher wedged the reader (found by
// tests/fuzz/service_requests_fuzz). Here it is a deserialization error: Fast DDS drops that sample and logs it,
// the reader goes on. Every ans endpoint registers its types through this.
#include <fastdds/rtps/common/SerializedPayload.h>

#include <exception>

namespace ans::dds {

template <typename PubSub>
class CheckedType final : public PubSub {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    try {
      return PubSub::deserialize(payload, data);
    } catch (const std::exception&) {
      return false;
    }
  }
};

}  // namespace ans::dds
