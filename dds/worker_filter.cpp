#include "dds/worker_filter.h"

#include <atomic>
#include <cstring>

namespace ans::dds::detail {
namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

std::atomic<std::uint64_t> filtered_out{0};

class WorkerFilter final : public fdds::IContentFilter {
 public:
  explicit WorkerFilter(std::string worker) : worker_(std::move(worker)) {}
  void set(std::string worker) { worker_ = std::move(worker); }
  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo&, const GUID_t&) const override {
    const bool mine = payload_addressed_to(payload, worker_);
    if (!mine) filtered_out.fetch_add(1, std::memory_order_relaxed);
    return mine;
  }

 private:
  std::string worker_;
};

}  // namespace

std::uint64_t filtered_out_count() { return filtered_out.load(std::memory_order_relaxed); }

bool payload_addressed_to(const eprosima::fastrtps::rtps::SerializedPayload_t& payload, const std::string& worker) {
  // CDR: 4-byte encapsulation header (byte 1: 0 big endian, 1 little endian), then the string as a uint32
  // length counting the terminating NUL, then its characters.
  if (payload.data == nullptr || payload.length < 8) return false;
  std::uint32_t n = 0;
  std::memcpy(&n, payload.data + 4, 4);
  if ((payload.data[1] & 1) == 0) n = __builtin_bswap32(n);
  if (n == 0 || n - 1 != worker.size() || 8 + static_cast<std::uint64_t>(n) > payload.length) return false;
  return std::memcmp(payload.data + 8, worker.data(), worker.size()) == 0;
}

ReturnCode_t WorkerFilterFactory::create_content_filter(const char*, const char*, const fdds::TopicDataType*,
                                                        const char* filter_expression,
                                                        const ParameterSeq& filter_parameters,
                                                        fdds::IContentFilter*& filter_instance) {
  if (filter_expression == nullptr || filter_parameters.length() != 0) return ReturnCode_t::RETCODE_BAD_PARAMETER;
  // Fast DDS passes the existing instance back when only the expression changes.
  if (auto* existing = dynamic_cast<WorkerFilter*>(filter_instance)) {
    existing->set(filter_expression);
  } else {
    filter_instance = new WorkerFilter(filter_expression);
  }
  return ReturnCode_t::RETCODE_OK;
}

ReturnCode_t WorkerFilterFactory::delete_content_filter(const char*, fdds::IContentFilter* filter_instance) {
  delete static_cast<WorkerFilter*>(filter_instance);
  return ReturnCode_t::RETCODE_OK;
}

WorkerFilterFactory& WorkerFilterFactory::instance() {
  static WorkerFilterFactory factory;
  return factory;
}

}  // namespace ans::dds::detail
