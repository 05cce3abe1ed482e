// Helper process for the DDS tests and the transport benchmark. Usage:
//   dds_peer MODE domain=D [discovery=HOST:PORT] [security=DIR identity=NAME] [shm=0] [datasharing=0]
//          [interface=IP|NAME] [timeout_ms=T]
// MODE: echo       answer each StepRequest with an ObservationBatch of as many envs (until SIGTERM)
//       idle       create endpoints (observation writer + reader, data-sharing), wait for SIGTERM
//       publish    write an ObservationBatch every 20 ms (until SIGTERM)
//       subscribe  print "received 1" after the first batch, or "received 0" on SIGTERM or when timeout_ms has
//                  passed since the later of its start and its reader's first match
//       inject     write StepRequests every 20 ms (until SIGTERM)
//       garbage    write undecodable and invalid StepRequests / EpisodeControls every 20 ms (until SIGTERM)
//       discovery  run a discovery server on address=A port=P (until SIGTERM)
// Prints "ready" once its endpoints exist; exits 0 on SIGTERM after deleting every DDS entity.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>

#include "common/error.h"
#include "dds/discovery_server.h"
#include "dds/endpoint.h"
#include "dds/shutdown.h"
#include "dds/topics.h"
#include "idl/controlPubSubTypes.h"
#include "idl/stepPubSubTypes.h"
#include "tests/dds/raw_type.h"

namespace {
using namespace std::chrono_literals;

namespace msg = ans::msg;
using ans::Error;

void ready() {
  std::printf("ready\n");
  std::fflush(stdout);
}

int run(const std::string& mode, std::map<std::string, std::string>& opt) {
  ans::dds::ShutdownSignal signals;
  if (mode == "discovery") {
    ans::dds::DiscoveryServerConfig c;
    c.address = opt.count("address") ? opt["address"] : "0.0.0.0";
    c.port = static_cast<std::uint16_t>(std::atoi(opt["port"].c_str()));
    c.domain_id = std::atoi(opt["domain"].c_str());
    ans::dds::DiscoveryServer server(c);
    ready();
    while (!ans::dds::ShutdownSignal::wait_for(1000ms)) {
    }
    return 0;
  }
  ans::dds::DdsConfig c;
  c.domain_id = std::atoi(opt["domain"].c_str());
  c.participant_name = "dds-peer-" + mode;
  c.discovery_server = opt["discovery"];
  c.security.dir = opt["security"];
  c.security.identity = opt["identity"];
  if (opt["shm"] == "0") c.transport.shm = false;
  if (opt["datasharing"] == "0") c.transport.data_sharing = false;
  if (!opt["interface"].empty()) c.transport.interfaces = {opt["interface"]};
  ans::dds::Participant p(c);
  if (opt["verbose"] == "1") std::fprintf(stderr, "dds_peer %s: participant %s\n", mode.c_str(), p.guid_prefix().c_str());
  msg::ObservationBatch batch;
  if (mode == "echo") {
    ans::dds::Reader<msg::StepRequestPubSubType> requests(p, ans::dds::topics::kStepRequest, ans::dds::profiles::kRequestReader);
    ans::dds::Writer<msg::ObservationBatchPubSubType> obs(p, ans::dds::topics::kObservation, ans::dds::profiles::kObservationWriter);
    ready();
    while (!(requests.matched() > 0 && obs.matched() > 0) && !ans::dds::ShutdownSignal::requested()) {
      ans::dds::detail::wait_until([&] { return requests.matched() > 0 && obs.matched() > 0; }, 200ms);
    }
    std::printf("matched\n");
    std::fflush(stdout);
    msg::StepRequest req;
    std::string sender;
    while (!ans::dds::ShutdownSignal::requested()) {
      if (!requests.take_wait(req, 200ms, &sender)) continue;
      // The requester may have matched our writer before we know its reader (see Writer::matched_participant):
      // a batch written before that never reaches it (VOLATILE), so wait for the match itself, not a fixed time.
      while (!obs.matched_participant(sender) && !ans::dds::ShutdownSignal::requested()) {
        ans::dds::detail::wait_until([&] { return obs.matched_participant(sender); }, 200ms);
      }
      batch.worker(req.worker());
      batch.request_id(req.request_id());
      batch.seq(req.seq());
      batch.envs().resize(req.env_ids().size());
      for (std::size_t i = 0; i < req.env_ids().size(); ++i) {
        batch.envs()[i].env_id(req.env_ids()[i]);
        batch.envs()[i].rgb()[0] = req.actions()[i];
        batch.envs()[i].depth_mm()[100] = static_cast<std::uint16_t>(req.request_id());
      }
      obs.write(batch);
    }
  } else if (mode == "idle") {
    ans::dds::Writer<msg::ObservationBatchPubSubType> w(p, ans::dds::topics::kObservation, ans::dds::profiles::kObservationWriter);
    ans::dds::Reader<msg::ObservationBatchPubSubType> r(p, ans::dds::topics::kObservation, ans::dds::profiles::kObservationReader);
    ready();
    while (!ans::dds::ShutdownSignal::wait_for(1000ms)) {
    }
  } else if (mode == "publish") {
    ans::dds::Writer<msg::ObservationBatchPubSubType> w(p, ans::dds::topics::kObservation, ans::dds::profiles::kObservationWriter);
    batch.worker("any");
    batch.envs().resize(1);
    ready();
    for (std::uint64_t i = 1; !ans::dds::ShutdownSignal::wait_for(20ms); ++i) {
      batch.request_id(i);
      w.write(batch);
    }
  } else if (mode == "inject") {
    ans::dds::Writer<msg::StepRequestPubSubType> w(p, ans::dds::topics::kStepRequest, ans::dds::profiles::kRequestWriter);
    msg::StepRequest req;
    req.worker(p.guid_prefix());
    req.env_ids({0});
    req.actions({0});
    ready();
    for (std::uint64_t i = 1; !ans::dds::ShutdownSignal::wait_for(20ms); ++i) {
      req.request_id(i);
      w.write(req);
    }
  } else if (mode == "garbage") {
    // A malformed publisher (scripts/soak.sh): every 20 ms, in turn, an undecodable StepRequest (a boolean of 7), an
    // undecodable EpisodeControl (a bad encapsulation header), a decodable StepRequest over the IDL bound and with
    // a bad action, and a RESET for an unknown environment. A server must answer or drop each and serve on.
    ans::dds::Writer<ans::test::RawType<msg::StepRequestPubSubType>> steps(p, ans::dds::topics::kStepRequest,
                                                                           ans::dds::profiles::kRequestWriter);
    ans::dds::Writer<ans::test::RawType<msg::EpisodeControlPubSubType>> controls(p, ans::dds::topics::kControl,
                                                                                 ans::dds::profiles::kControlWriter);
    msg::StepRequest req;
    req.worker(p.guid_prefix());
    req.env_ids(std::vector<std::uint32_t>(17, 0));
    req.actions(std::vector<std::uint8_t>(17, 9));
    msg::EpisodeControl reset;
    reset.worker(p.guid_prefix());
    reset.kind(msg::CONTROL_RESET);
    reset.env_ids({4000000000u});
    ready();
    for (std::uint64_t i = 1; !ans::dds::ShutdownSignal::wait_for(20ms); ++i) {
      req.request_id(i), req.seq(i), reset.request_id(i);
      ans::test::RawSample s = ans::test::serialized<msg::StepRequestPubSubType>(req);
      ans::test::RawSample ctl = ans::test::serialized<msg::EpisodeControlPubSubType>(reset);
      msg::StepRequest flipped = req;
      flipped.want_supervision(!req.want_supervision());
      const std::size_t bool_at =
          ans::test::first_difference(s, ans::test::serialized<msg::StepRequestPubSubType>(flipped));
      switch (i % 4) {
        case 0: s.bytes[bool_at] = 7; steps.write(s); break;  // want_supervision: a boolean of 7
        case 1: ctl.bytes[0] = 0x42; controls.write(ctl); break;
        case 2: steps.write(s); break;
        default: controls.write(ctl); break;
      }
    }
  } else if (mode == "subscribe") {
    ans::dds::Reader<msg::ObservationBatchPubSubType> r(p, ans::dds::topics::kObservation, ans::dds::profiles::kObservationReader);
    ready();
    const auto timeout =
        std::chrono::milliseconds(opt.count("timeout_ms") ? std::atoi(opt["timeout_ms"].c_str()) : 5000);
    // The timeout runs from the first match too: how long discovery takes on a loaded machine is not the
    // question, whether a matched writer's sample arrives is (a sample that reached the reader before it knew
    // the writer comes again on the writer's next heartbeat).
    auto deadline = std::chrono::steady_clock::now() + timeout;
    bool got = false, matched = false;
    while (!got && !ans::dds::ShutdownSignal::requested() && std::chrono::steady_clock::now() < deadline) {
      got = r.take_wait(batch, 100ms);
      if (!matched && r.matched() > 0) {
        matched = true;
        deadline = std::max(deadline, std::chrono::steady_clock::now() + timeout);
      }
    }
    std::printf("received %d\n", got ? 1 : 0);
    std::fflush(stdout);
  } else {
    throw Error("dds_peer: unknown mode " + mode);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: dds_peer MODE key=value...\n");
    return 2;
  }
  std::map<std::string, std::string> opt;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    const auto eq = a.find('=');
    if (eq == std::string::npos) {
      std::fprintf(stderr, "dds_peer: bad option %s\n", argv[i]);
      return 2;
    }
    opt[a.substr(0, eq)] = a.substr(eq + 1);
  }
  try {
    return run(argv[1], opt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_peer: %s\n", e.what());
    return 1;
  }
}
