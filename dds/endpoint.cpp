#include "dds/endpoint.h"

#include <cstdio>

#include <fastdds/rtps/common/InstanceHandle.h>

namespace ans::dds {

std::string participant_of(const eprosima::fastdds::dds::InstanceHandle_t& handle) {
  const eprosima::fastrtps::rtps::GUID_t guid = eprosima::fastrtps::rtps::iHandle2GUID(handle);
  char hex[2 * eprosima::fastrtps::rtps::GuidPrefix_t::size + 1] = {};
  for (unsigned i = 0; i < eprosima::fastrtps::rtps::GuidPrefix_t::size; ++i) {
    std::snprintf(hex + 2 * i, 3, "%02x", static_cast<unsigned>(guid.guidPrefix.value[i]));
  }
  return hex;
}

}  // namespace ans::dds
