// DDS Security with certificates from scripts/make-certs.sh. This process is a secured server (identity
// "server"): it reads step requests and publishes observation batches. Peers: valid workers (positive controls),
// and intruders without security or with certificates from another CA, which must neither read observations nor
// inject step requests. Domain ids 106, 107.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <set>

#include "dds/endpoint.h"
#include "dds/topics.h"
#include "idl/stepPubSubTypes.h"
#include "tests/dds/batch_publisher.h"
#include "tests/dds/child_process.h"

namespace ans::dds {
namespace {
using namespace std::chrono_literals;
namespace fs = std::filesystem;

constexpr int kDomain = 106;

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("ans-security-test-" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

bool make_certs(const std::string& dir, const std::string& ca_name) {
  const std::string cmd = std::string(ANS_SOURCE_DIR) + "/scripts/make-certs.sh '" + dir + "' --ca-name '" +
                          ca_name + "' > /dev/null";
  return std::system(cmd.c_str()) == 0;
}

std::vector<std::string> peer(const std::string& mode, const std::string& security_dir, int timeout_ms = 0) {
  std::vector<std::string> argv{ANS_DDS_PEER, mode, "domain=" + std::to_string(kDomain)};
  if (!security_dir.empty()) {
    argv.push_back("security=" + security_dir);
    argv.push_back("identity=worker");
  }
  if (timeout_ms > 0) argv.push_back("timeout_ms=" + std::to_string(timeout_ms));
  return argv;
}

TEST(Security, OnlyParticipantsWithValidCertificatesExchangeData) {
  if (std::system("command -v openssl > /dev/null") != 0) GTEST_SKIP() << "openssl not installed";
  TempDir tmp;
  const std::string good = tmp / "pki";
  const std::string rogue = tmp / "rogue-pki";
  ASSERT_TRUE(make_certs(good, "ans test CA")) << "scripts/make-certs.sh failed";
  ASSERT_TRUE(make_certs(rogue, "some other CA"));
  ASSERT_TRUE(make_certs(good, "ans test CA")) << "make-certs.sh is not idempotent";

  DdsConfig c;
  c.domain_id = kDomain;
  c.participant_name = "secure-server";
  c.security = {good, "server"};
  Participant server(c);
  Reader<msg::StepRequestPubSubType> requests(server, topics::kStepRequest, profiles::kRequestReader);
  Writer<msg::ObservationBatchPubSubType> observations(server, topics::kObservation, profiles::kObservationWriter);

  // Intruders first, so that they are up for the whole exchange.
  test::ChildProcess sub_none(peer("subscribe", "", 60000));
  test::ChildProcess sub_rogue(peer("subscribe", rogue, 60000));
  test::ChildProcess inject_none(peer("inject", ""));
  test::ChildProcess inject_rogue(peer("inject", rogue));
  test::ChildProcess sub_good(peer("subscribe", good, 30000));
  test::ChildProcess inject_good(peer("inject", good));
  for (auto* p : {&sub_none, &sub_rogue, &inject_none, &inject_rogue, &sub_good, &inject_good}) {
    ASSERT_EQ(p->line(), "ready");
  }

  test::BatchPublisher publisher(observations, 2);

  // Positive controls: a valid worker reads observations and its step requests arrive.
  EXPECT_EQ(sub_good.line(), "received 1") << "a worker with valid certificates got no observation";
  std::set<std::string> senders;
  msg::StepRequest req;
  std::string sender;
  // Each pair of secure participants runs its own PKI-DH handshake (resent every 500 ms until answered), and on a
  // loaded machine the one with the injector can finish long after the subscriber's: wait for that match, then
  // time the data from it. 120 s only bounds a failure; a healthy run matches in well under a second.
  ASSERT_TRUE(requests.wait_for_matched(1, 120s)) << "the request reader never matched the valid worker's writer";
  ASSERT_TRUE(requests.take_wait(req, 20s, &sender)) << "no step request from the matched valid worker";
  senders.insert(sender);
  // Let the intruders try for a while longer while data flows both ways.
  const auto until = std::chrono::steady_clock::now() + 2s;
  while (std::chrono::steady_clock::now() < until) {
    if (requests.take_wait(req, 100ms, &sender)) senders.insert(sender);
  }
  publisher.stop();

  EXPECT_EQ(senders.size(), 1u) << "step requests arrived from a participant without valid certificates";
  // Only the valid injector (the valid subscriber has exited after its sample).
  EXPECT_EQ(requests.matched(), 1) << "the request reader matched a writer without valid certificates";
  EXPECT_EQ(observations.matched(), 0) << "the observation writer matched a reader without valid certificates";
  for (auto* p : {&sub_none, &sub_rogue}) {
    ::kill(p->pid(), SIGTERM);
    EXPECT_EQ(p->line(), "received 0") << "an intruder read an observation";
    EXPECT_EQ(p->wait(), 0);
  }
  for (auto* p : {&inject_none, &inject_rogue, &inject_good}) EXPECT_EQ(p->stop(), 0);
  EXPECT_EQ(sub_good.wait(), 0);
}

TEST(Security, ParticipantWithBrokenCertificateIsRefusedAtCreation) {
  if (std::system("command -v openssl > /dev/null") != 0) GTEST_SKIP() << "openssl not installed";
  TempDir tmp;
  const std::string dir = tmp / "pki";
  ASSERT_TRUE(make_certs(dir, "ans test CA"));
  // The worker's certificate replaced by one of another CA: the local identity does not validate.
  ASSERT_TRUE(make_certs(tmp / "other", "other CA"));
  fs::copy_file(tmp / "other/worker/cert.pem", dir + "/worker/cert.pem", fs::copy_options::overwrite_existing);
  fs::copy_file(tmp / "other/worker/key.pem", dir + "/worker/key.pem", fs::copy_options::overwrite_existing);
  DdsConfig c;
  c.domain_id = kDomain + 1;
  c.security = {dir, "worker"};
  EXPECT_THROW(Participant{c}, Error);
}

}  // namespace
}  // namespace ans::dds
