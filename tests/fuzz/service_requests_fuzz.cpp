// The server's request checks fed with arbitrary CDR bytes through the generated deserialisers: the first byte picks
// the message (StepRequest or EpisodeControl) and the sender (one of two joined workers or a stranger), the rest is
// the CDR payload. What the service does with a sample before any environment is touched (validate_step /
// validate_control against a pool of 8 envs, 4 and 2 of them owned).
#include "idl/controlPubSubTypes.h"
#include "idl/stepPubSubTypes.h"
#include "server/service/request_validator.h"
#include "tests/fuzz/cdr.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

using namespace ans::service;

struct Server {
  EnvPool pool;
  SessionManager sessions;
  Server() : pool(config()), sessions(pool, SessionConfig{}) {
    sessions.join("w1", 4);
    sessions.join("w2", 2);
  }
  static EnvPoolConfig config() {
    EnvPoolConfig c;
    c.num_envs = 8;
    c.scenes = {"val-000", "val-001"};
    return c;
  }
};

const char* const kSenders[] = {"w1", "w2", "stranger"};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static Server server;
  const std::string sender = kSenders[(data[0] >> 1) % 3];
  const std::span<const std::uint8_t> cdr(data + 1, size - 1);
  ans::fuzz::accept_errors([&] {
    if ((data[0] & 1) == 0) {
      ans::msg::StepRequest m;
      if (!ans::fuzz::from_cdr<ans::msg::StepRequestPubSubType>(cdr, m)) return;
      const std::string claimed = m.worker().to_string();
      const StepRequestView v{sender, claimed, m.request_id(), m.seq(), m.env_ids(), m.actions()};
      if (auto r = validate_step(v, server.sessions)) (void)r->reason.size();
    } else {
      ans::msg::EpisodeControl m;
      if (!ans::fuzz::from_cdr<ans::msg::EpisodeControlPubSubType>(cdr, m)) return;
      const std::string claimed = m.worker().to_string(), scene = m.scene().to_string();
      const ControlView v{sender, claimed, m.request_id(), static_cast<std::uint32_t>(m.kind()), m.env_ids(), scene};
      if (auto r = validate_control(v, server.sessions)) (void)r->reason.size();
    }
  });
  return 0;
}

extern "C" void ans_fuzz_seeds(void (*emit)(const std::uint8_t*, std::size_t)) {
  auto put = [&](std::uint8_t head, const std::vector<std::uint8_t>& cdr) {
    std::vector<std::uint8_t> x{head};
    x.insert(x.end(), cdr.begin(), cdr.end());
    emit(x.data(), x.size());
  };
  ans::msg::StepRequest s;
  s.worker("w1");
  s.request_id(3);
  s.seq(3);
  s.env_ids({0, 1, 2});
  s.actions({0, 1, 2});
  put(0, ans::fuzz::to_cdr<ans::msg::StepRequestPubSubType>(s));
  for (const auto kind : {ans::msg::CONTROL_JOIN, ans::msg::CONTROL_RESET, ans::msg::CONTROL_RELEASE}) {
    ans::msg::EpisodeControl c;
    c.worker("w1");
    c.request_id(4);
    c.kind(kind);
    c.count(2);
    c.env_ids({1});
    c.scene("val-001");
    c.episode_id(7);
    put(1, ans::fuzz::to_cdr<ans::msg::EpisodeControlPubSubType>(c));
  }
}
