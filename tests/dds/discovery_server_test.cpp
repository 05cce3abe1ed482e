// Discovery through a discovery server only: two clients (this process's writer, a dds_peer reader) do not match
// while no server runs, and match once a dds_peer discovery server (ans::dds::DiscoveryServer, what `ans
// discovery` runs) is up. Domain id 105, server port 17105.
#include <gtest/gtest.h>

#include <thread>

#include "dds/endpoint.h"
#include "dds/topics.h"
#include "idl/stepPubSubTypes.h"
#include "tests/dds/batch_publisher.h"
#include "tests/dds/child_process.h"

namespace ans::dds {
namespace {
using namespace std::chrono_literals;

constexpr int kDomain = 105;
constexpr const char* kServer = "127.0.0.1:17105";

TEST(DiscoveryServer, ClientsMatchOnlyThroughTheServer) {
  const std::string domain = "domain=" + std::to_string(kDomain);
  test::ChildProcess reader({ANS_DDS_PEER, "subscribe", domain, std::string("discovery=") + kServer,
                             "timeout_ms=15000"});
  ASSERT_EQ(reader.line(), "ready");

  DdsConfig c;
  c.domain_id = kDomain;
  c.participant_name = "ds-writer";
  c.discovery_server = kServer;
  Participant p(c);
  Writer<msg::ObservationBatchPubSubType> w(p, topics::kObservation, profiles::kObservationWriter);

  // Multicast discovery would match two participants on one host in 20-100 ms; clients must not.
  std::this_thread::sleep_for(1500ms);
  EXPECT_EQ(w.matched(), 0) << "clients matched without a discovery server";

  test::ChildProcess server({ANS_DDS_PEER, "discovery", domain, "address=127.0.0.1", "port=17105"});
  ASSERT_EQ(server.line(), "ready");
  ASSERT_TRUE(w.wait_for_matched(1, 60s)) << "no match through the discovery server";

  // The writer knows the reader now, but the reader may not know the writer yet: write until it reports a sample.
  test::BatchPublisher publisher(w, 1);
  EXPECT_EQ(reader.line(), "received 1");
  publisher.stop();
  EXPECT_EQ(reader.wait(), 0);
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace ans::dds
