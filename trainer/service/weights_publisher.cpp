#include "trainer/service/weights_publisher.h"

#include "agent/worker/trainer_wire.h"
#include "common/error.h"
#include "common/log.h"
#include "dds/endpoint.h"
#include "dds/topics.h"
#include "idl/weightsPubSubTypes.h"

namespace ans::trainer {

struct WeightsPublisher::Impl {
  explicit Impl(dds::Participant& p) : writer(p, dds::topics::kWeights, dds::profiles::kWeightsWriter) {}
  dds::Writer<msg::WeightsChunkPubSubType> writer;
  std::map<std::string, std::uint64_t> last;
  std::uint64_t bytes = 0;
};

WeightsPublisher::WeightsPublisher(dds::Participant& participant) : impl_(std::make_unique<Impl>(participant)) {}
WeightsPublisher::~WeightsPublisher() = default;

bool WeightsPublisher::publish(const std::string& model, std::uint64_t version, const std::string& blob) {
  auto& last = impl_->last[model];
  require(version > last, "weights '" + model + "': version " + std::to_string(version) + " after " +
                              std::to_string(last) + " (versions must increase)");
  last = version;
  for (const msg::WeightsChunk& c : worker::wire::chunk_weights(model, version, blob)) {
    if (!impl_->writer.write(c)) {
      log::warn("trainer", "weights '", model, "' v", version, ": chunk ", c.chunk_index(), " not written");
      return false;
    }
    impl_->bytes += c.data().size();
  }
  return true;
}

int WeightsPublisher::matched() const { return impl_->writer.matched(); }
std::uint64_t WeightsPublisher::bytes_sent() const { return impl_->bytes; }

}  // namespace ans::trainer
