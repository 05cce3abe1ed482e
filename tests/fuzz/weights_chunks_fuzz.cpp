// Weight-chunk reassembly (agent/worker/trainer_wire.h WeightsAssembler): a stream of chunks decoded from the
// input (CDR of WeightsChunk, one after another, as a worker's reader would take them) into one assembler per
// input; what it delivers must be crc-checked and complete, and nothing it is fed may crash or throw.
#include "agent/worker/trainer_wire.h"
#include "idl/weightsPubSubTypes.h"
#include "tests/fuzz/cdr.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace wire = ans::worker::wire;
  wire::WeightsAssembler assembler;
  std::size_t at = 0;
  ans::fuzz::accept_errors([&] {
    // Framing: 2-byte little-endian length, then that many CDR bytes; up to 16 chunks.
    for (int k = 0; k < 16 && at + 2 <= size; ++k) {
      const std::size_t n = std::min<std::size_t>(data[at] | (data[at + 1] << 8), size - at - 2);
      ans::msg::WeightsChunk chunk;
      const bool ok = ans::fuzz::from_cdr<ans::msg::WeightsChunkPubSubType>({data + at + 2, n}, chunk);
      at += 2 + n;
      if (!ok) continue;
      std::string note;
      if (auto blob = assembler.add(chunk, &note)) {
        const std::span<const std::uint8_t> b(reinterpret_cast<const std::uint8_t*>(blob->bytes.data()), blob->bytes.size());
        if (wire::crc32(b) != chunk.crc32() || blob->bytes.size() != chunk.total_bytes()) std::abort();
      }
    }
  });
  return 0;
}

extern "C" void ans_fuzz_seeds(void (*emit)(const std::uint8_t*, std::size_t)) {
  namespace wire = ans::worker::wire;
  // A 600-byte blob in chunks would need kWeightsChunkBytes-sized pieces; small blobs are one chunk each, so the
  // seeds are two versions of two models (delivery, supersession, a stale version).
  std::vector<std::uint8_t> x;
  auto frame = [&](const ans::msg::WeightsChunk& c) {
    const auto cdr = ans::fuzz::to_cdr<ans::msg::WeightsChunkPubSubType>(c);
    x.push_back(static_cast<std::uint8_t>(cdr.size() & 0xff));
    x.push_back(static_cast<std::uint8_t>(cdr.size() >> 8));
    x.insert(x.end(), cdr.begin(), cdr.end());
  };
  for (const auto& c : wire::chunk_weights("slam", 2, std::string(300, 'a'))) frame(c);
  for (const auto& c : wire::chunk_weights("local", 1, std::string(200, 'b'))) frame(c);
  for (const auto& c : wire::chunk_weights("slam", 1, std::string(100, 'c'))) frame(c);
  emit(x.data(), x.size());
  x.clear();
  // One chunk of a multi-chunk blob, with its header promising more.
  auto parts = wire::chunk_weights("global", 3, std::string(ans::msg::kWeightsChunkBytes + 10, 'd'));
  parts[1].data().resize(10);
  frame(parts[1]);
  parts[0].data().resize(200);  // a short first chunk
  frame(parts[0]);
  emit(x.data(), x.size());
}
