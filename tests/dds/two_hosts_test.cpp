// Two hosts without multicast: network namespaces A and B joined by a veth pair (10.200.108.0/24, multicast off
// on both ends). A runs the discovery server and a writer, B a reader; every peer uses UDP only (no SHM, no
// data-sharing, which would cross namespaces through the shared /dev/shm), has its namespace's hostname, and
// discovers only through the server.
// Needs root and iproute2; skips otherwise. Domain id 108.
//
// Why it once failed: a veth's operstate turns "up" only ~1 s after `ip link set up` (link watch). Fast DDS lists
// interfaces once, at participant creation, and skips those not yet running; a peer started earlier announced
// only 127.0.0.1, so the server answered the reader at A's loopback and B received nothing. The test waits for
// both ends to be up (a person typing the commands never noticed).
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/dds/child_process.h"

namespace ans::dds {
namespace {

constexpr const char* kDomain = "domain=108";
constexpr const char* kServerAddress = "10.200.108.1";
constexpr const char* kReaderAddress = "10.200.108.2";

int sh(const std::string& cmd) { return std::system((cmd + " > /dev/null 2>&1").c_str()); }

std::string sh_output(const std::string& cmd) {
  std::string out;
  if (FILE* f = ::popen((cmd + " 2>/dev/null").c_str(), "r")) {
    char buf[256];
    while (std::fgets(buf, sizeof buf, f) != nullptr) out += buf;
    ::pclose(f);
  }
  return out;
}

constexpr const char* kNamespacePrefix = "ans-test-";

// Namespaces of an earlier run killed before its destructor (ctest timeout, SIGKILL): ans-test-{a,b}-PID whose
// PID is gone.
void delete_stale_namespaces() {
  std::istringstream list(sh_output("ip netns list"));
  for (std::string line; std::getline(list, line);) {
    const std::string name = line.substr(0, line.find(' '));
    if (name.rfind(kNamespacePrefix, 0) != 0 || name.size() < 12) continue;
    const int pid = std::atoi(name.c_str() + 11);  // after "ans-test-a-"
    if (pid > 0 && ::kill(pid, 0) != 0) sh("ip netns del " + name);
  }
}

// Two namespaces and the veth pair between them; the destructor deletes them (the veth goes with its namespace),
// also when the test fails half way.
class NamespacePair {
 public:
  NamespacePair()
      : a_(std::string(kNamespacePrefix) + "a-" + std::to_string(::getpid())),
        b_(std::string(kNamespacePrefix) + "b-" + std::to_string(::getpid())) {}
  ~NamespacePair() {
    if (made_a_) sh("ip netns del " + a_);
    if (made_b_) sh("ip netns del " + b_);
  }
  NamespacePair(const NamespacePair&) = delete;
  NamespacePair& operator=(const NamespacePair&) = delete;

  // "" on success, else what failed.
  std::string create() {
    made_a_ = sh("ip netns add " + a_) == 0;
    if (!made_a_) return "ip netns add " + a_;
    made_b_ = sh("ip netns add " + b_) == 0;
    if (!made_b_) return "ip netns add " + b_;
    const std::string va = "vans" + std::to_string(::getpid() % 100000) + "a";
    const std::string vb = "vans" + std::to_string(::getpid() % 100000) + "b";
    for (const std::string& cmd : {
             "ip link add " + va + " netns " + a_ + " type veth peer name " + vb + " netns " + b_,
             in(a_) + "ip addr add " + kServerAddress + "/24 dev " + va,
             in(b_) + "ip addr add " + kReaderAddress + "/24 dev " + vb,
             in(a_) + "ip link set " + va + " multicast off up",
             in(b_) + "ip link set " + vb + " multicast off up",
             in(a_) + "ip link set lo up",
             in(b_) + "ip link set lo up",
         }) {
      if (sh(cmd) != 0) return cmd;
    }
    if (!running(a_, va) || !running(b_, vb)) return "veth " + va + "/" + vb + " not up within 5 s";
    va_ = va;
    vb_ = vb;
    return "";
  }
  // A second veth pair between the namespaces (10.201.108.0/24, multicast on, both ends), and multicast routed over
  // the first pair (so whatever does not pick an interface itself uses that one). IPv6 off: no neighbour chatter in
  // the byte counts.
  std::string add_second_link() {
    va2_ = "vans" + std::to_string(::getpid() % 100000) + "c";
    vb2_ = "vans" + std::to_string(::getpid() % 100000) + "d";
    for (const std::string& cmd : {
             "ip link add " + va2_ + " netns " + a_ + " type veth peer name " + vb2_ + " netns " + b_,
             in(a_) + "sysctl -w net.ipv6.conf.all.disable_ipv6=1",
             in(b_) + "sysctl -w net.ipv6.conf.all.disable_ipv6=1",
             in(a_) + "ip addr add 10.201.108.1/24 dev " + va2_,
             in(b_) + "ip addr add 10.201.108.2/24 dev " + vb2_,
             in(a_) + "ip link set " + va_ + " multicast on",
             in(b_) + "ip link set " + vb_ + " multicast on",
             in(a_) + "ip link set " + va2_ + " multicast on up",
             in(b_) + "ip link set " + vb2_ + " multicast on up",
             in(a_) + "ip route add 224.0.0.0/4 dev " + va_,
             in(b_) + "ip route add 224.0.0.0/4 dev " + vb_,
         }) {
      if (sh(cmd) != 0) return cmd;
    }
    if (!running(a_, va2_) || !running(b_, vb2_)) return "veth " + va2_ + "/" + vb2_ + " not up within 5 s";
    return "";
  }
  // Bytes B received on the first / second link so far.
  long long b_rx_first() const { return rx_bytes(b_, vb_); }
  long long b_rx_second() const { return rx_bytes(b_, vb2_); }
  std::vector<std::string> exec_in_a(std::vector<std::string> argv) const { return prefixed(a_, std::move(argv)); }
  std::vector<std::string> exec_in_b(std::vector<std::string> argv) const { return prefixed(b_, std::move(argv)); }

 private:
  static std::string in(const std::string& ns) { return "ip netns exec " + ns + " "; }
  // Fast DDS announces only interfaces that are running when a participant is created (see the top).
  static bool running(const std::string& ns, const std::string& dev) {
    for (int i = 0; i < 100; ++i) {
      if (sh_output(in(ns) + "cat /sys/class/net/" + dev + "/operstate").rfind("up", 0) == 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }
  // Each "host" also gets its own hostname (a UTS namespace): Fast DDS derives the host part of the GUID from the
  // hostname and sends to peers with the same one over 127.0.0.1, which does not cross namespaces.
  static std::vector<std::string> prefixed(const std::string& ns, std::vector<std::string> argv) {
    std::vector<std::string> out{"ip", "netns", "exec", ns, "unshare", "--uts", "sh", "-c",
                                 "hostname " + ns + " && exec \"$0\" \"$@\""};
    out.insert(out.end(), argv.begin(), argv.end());
    return out;
  }
  static long long rx_bytes(const std::string& ns, const std::string& dev) {
    return std::atoll(sh_output(in(ns) + "cat /sys/class/net/" + dev + "/statistics/rx_bytes").c_str());
  }
  std::string a_, b_, va_, vb_, va2_, vb2_;
  bool made_a_ = false, made_b_ = false;
};

TEST(TwoHosts, DiscoveryServerAcrossVethWithoutMulticast) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to create network namespaces";
  if (sh("command -v ip") != 0) GTEST_SKIP() << "iproute2 (ip) not installed";
  if (sh("command -v unshare") != 0) GTEST_SKIP() << "util-linux (unshare) not installed";
  delete_stale_namespaces();
  NamespacePair hosts;  // declared before the children: they die first, then the namespaces go
  if (const std::string failed = hosts.create(); !failed.empty()) {
    GTEST_SKIP() << "cannot create network namespaces here (" << failed << " failed)";
  }

  const std::string server = std::string("discovery=") + kServerAddress + ":11811";
  test::ChildProcess discovery(
      hosts.exec_in_a({ANS_DDS_PEER, "discovery", kDomain, std::string("address=") + kServerAddress, "port=11811"}));
  ASSERT_EQ(discovery.line(), "ready");
  test::ChildProcess reader(
      hosts.exec_in_b({ANS_DDS_PEER, "subscribe", kDomain, server, "shm=0", "datasharing=0", "timeout_ms=10000"}));
  ASSERT_EQ(reader.line(), "ready");
  test::ChildProcess writer(hosts.exec_in_a({ANS_DDS_PEER, "publish", kDomain, server, "shm=0", "datasharing=0"}));
  ASSERT_EQ(writer.line(), "ready");

  EXPECT_EQ(reader.line(), "received 1") << "the reader in namespace B got no observation batch from A";
  EXPECT_EQ(reader.wait(), 0);
  EXPECT_EQ(writer.stop(), 0);
  EXPECT_EQ(discovery.stop(), 0);
}

}  // namespace
}  // namespace ans::dds

namespace ans::dds {
namespace {

// Two links between the "hosts" (issue 15): with `--interface` (here dds_peer's interface=) on both ends, or with a
// user's FASTRTPS_DEFAULT_PROFILES_FILE whose transport says so, discovery (multicast) and the batches all go over
// the second link, although multicast is routed over the first. Without either, the same peers use the first link
// too (Fast DDS sends to every locator a peer announces): the measurement can tell. Domain id 198.
enum class Pin { kNone, kOption, kUserProfile };

// A user's Fast DDS profiles file whose default participant uses one UDPv4 transport on `address` only.
std::string user_profile(const std::string& dir, const std::string& address) {
  const std::string path = dir + "/user-" + address + ".xml";
  FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return "";
  std::fprintf(f,
               "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n"
               "<dds xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\"><profiles>\n"
               "<transport_descriptors><transport_descriptor><transport_id>pinned</transport_id><type>UDPv4</type>\n"
               "<interfaceWhiteList><address>%s</address></interfaceWhiteList></transport_descriptor>\n"
               "</transport_descriptors>\n"
               "<participant profile_name=\"user\" is_default_profile=\"true\"><rtps>\n"
               "<userTransports><transport_id>pinned</transport_id></userTransports>\n"
               "<useBuiltinTransports>false</useBuiltinTransports></rtps></participant>\n"
               "</profiles></dds>\n",
               address.c_str());
  std::fclose(f);
  return path;
}

std::pair<long long, long long> run_pair(NamespacePair& hosts, Pin pin) {
  auto peer = [&](const std::string& mode, const std::string& address, std::vector<std::string> args) {
    std::vector<std::string> argv;
    if (pin == Pin::kUserProfile)
      argv = {"env", "FASTRTPS_DEFAULT_PROFILES_FILE=" + user_profile(::testing::TempDir(), address)};
    argv.push_back(ANS_DDS_PEER);
    argv.push_back(mode);
    argv.push_back("domain=198");
    argv.insert(argv.end(), args.begin(), args.end());
    if (pin == Pin::kOption) argv.push_back("interface=" + address);
    return argv;
  };
  const long long first0 = hosts.b_rx_first(), second0 = hosts.b_rx_second();
  test::ChildProcess reader(hosts.exec_in_b(peer("subscribe", "10.201.108.2", {"shm=0", "datasharing=0", "timeout_ms=10000"})));
  EXPECT_EQ(reader.line(), "ready");
  test::ChildProcess writer(hosts.exec_in_a(peer("publish", "10.201.108.1", {"shm=0", "datasharing=0"})));
  EXPECT_EQ(writer.line(), "ready");
  EXPECT_EQ(reader.line(), "received 1") << "pin " << static_cast<int>(pin);
  EXPECT_EQ(reader.wait(), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the writer keeps sending to nobody, or to B
  EXPECT_EQ(writer.stop(), 0);
  return {hosts.b_rx_first() - first0, hosts.b_rx_second() - second0};
}

TEST(TwoHosts, TrafficStaysOnTheChosenInterface) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to create network namespaces";
  if (sh("command -v ip") != 0 || sh("command -v unshare") != 0) GTEST_SKIP() << "iproute2 / util-linux missing";
  delete_stale_namespaces();
  NamespacePair hosts;
  if (const std::string failed = hosts.create(); !failed.empty()) GTEST_SKIP() << "no namespaces here (" << failed << ")";
  if (const std::string failed = hosts.add_second_link(); !failed.empty()) GTEST_SKIP() << failed << " failed";

  const auto [free_first, free_second] = run_pair(hosts, Pin::kNone);
  const auto [pinned_first, pinned_second] = run_pair(hosts, Pin::kOption);
  const auto [user_first, user_second] = run_pair(hosts, Pin::kUserProfile);
  std::printf("bytes B received on link 1 / link 2: unpinned %lld / %lld, --interface link 2 %lld / %lld, a user's "
              "profile pinning link 2 %lld / %lld\n",
              free_first, free_second, pinned_first, pinned_second, user_first, user_second);
  EXPECT_GT(free_first, 10000) << "unpinned peers did not use the first link: the measurement cannot tell";
  EXPECT_GT(pinned_second, 10000);
  EXPECT_LT(pinned_first, 1000) << "pinned to the second link, B still received on the first";
  EXPECT_GT(user_second, 10000);
  EXPECT_LT(user_first, 1000) << "the user's profile pinned the second link, B still received on the first";
}

}  // namespace
}  // namespace ans::dds
