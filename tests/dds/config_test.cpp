#include "dds/config.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "dds/qos.h"

namespace ans::dds {
namespace {

TEST(DdsConfig, DefaultsAreValid) { EXPECT_NO_THROW(DdsConfig{}.validate()); }

TEST(DdsConfig, RejectsDomainOutsideFastDdsRange) {
  DdsConfig c;
  c.domain_id = 233;
  EXPECT_THROW(c.validate(), Error);
  c.domain_id = -1;
  EXPECT_THROW(c.validate(), Error);
  c.domain_id = 232;
  EXPECT_NO_THROW(c.validate());
}

TEST(DdsConfig, RejectsNoTransportAndTinySegment) {
  DdsConfig c;
  c.transport.shm = false;
  c.transport.udp = false;
  EXPECT_THROW(c.validate(), Error);
  c.transport.shm = true;
  c.transport.shm_segment_bytes = 4096;
  EXPECT_THROW(c.validate(), Error);
}

TEST(DdsConfig, DiscoveryServerNeedsUdp) {
  DdsConfig c;
  c.discovery_server = "127.0.0.1:11811";
  EXPECT_NO_THROW(c.validate());
  c.transport.udp = false;
  EXPECT_THROW(c.validate(), Error);
}

TEST(DdsConfig, SecurityNamesMissingFile) {
  DdsConfig c;
  c.security.dir = "/nonexistent-ans-certs";
  c.security.identity = "server";
  try {
    c.validate();
    FAIL() << "expected ans::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-ans-certs/ca.pem"), std::string::npos) << e.what();
  }
  c.security.identity.clear();
  EXPECT_THROW(c.validate(), Error);
}

// `--interface` takes an address or a name (loopback exists everywhere); an unknown one is named in the error.
TEST(DdsConfig, InterfacesResolveByNameOrAddressAndUnknownOnesAreNamed) {
  EXPECT_EQ(resolve_interfaces({"lo"}), std::vector<std::string>{"127.0.0.1"});
  EXPECT_EQ(resolve_interfaces({"127.0.0.1"}), std::vector<std::string>{"127.0.0.1"});
  EXPECT_TRUE(resolve_interfaces({}).empty());
  DdsConfig c;
  c.transport.interfaces = {"ans-no-such-if0"};
  try {
    c.validate();
    ADD_FAILURE() << "an unknown interface was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ans-no-such-if0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("lo 127.0.0.1"), std::string::npos) << e.what();
  }
  c.transport.interfaces = {"lo"};
  c.transport.udp = false;
  EXPECT_THROW(c.validate(), Error);  // nothing to pin without UDP
}

TEST(ParseHostPort, AcceptsAddressAndName) {
  const HostPort a = parse_host_port("10.1.2.3:11811");
  EXPECT_EQ(a.host, "10.1.2.3");
  EXPECT_EQ(a.port, 11811);
  const HostPort b = parse_host_port("localhost:7");
  EXPECT_EQ(b.host, "127.0.0.1");
  EXPECT_EQ(b.port, 7);
}

TEST(ParseHostPort, RejectsMalformed) {
  for (const char* bad : {"", "host", ":11811", "10.0.0.1:", "10.0.0.1:0", "10.0.0.1:65536", "10.0.0.1:12x",
                          "no-such-host.invalid:11811"}) {
    EXPECT_THROW(parse_host_port(bad), Error) << bad;
  }
}

TEST(QosProfiles, FoundNextToTheBuildTree) {
  const std::string path = find_qos_profiles_file();
  EXPECT_NE(path.find(kQosProfilesFileName), std::string::npos);
  EXPECT_THROW(find_qos_profiles_file("/nonexistent/ans_profiles.xml"), Error);
}

}  // namespace
}  // namespace ans::dds
