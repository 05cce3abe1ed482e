#include "server/service/request_validator.h"

#include <gtest/gtest.h>

namespace ans::service {
namespace {

struct ValidatorFixture : ::testing::Test {
  void SetUp() override {
    sessions.join("w1", 2);  // envs 0, 1
    sessions.join("w2", 2);  // envs 2, 3
  }
  std::optional<RejectCode> check(std::vector<std::uint32_t> envs, std::vector<std::uint8_t> actions,
                                  std::string sender = "w1", std::string claimed = "w1", std::uint64_t seq = 1) {
    StepRequestView v{sender, claimed, 9, seq, envs, actions};
    auto r = validate_step(v, sessions);
    if (!r) return std::nullopt;
    EXPECT_NE(r->reason.find("step request 9"), std::string::npos) << r->reason;
    return r->code;
  }
  EnvPool pool{EnvPoolConfig{5, {"s"}}};
  SessionManager sessions{pool, SessionConfig{3, 8}};
};

TEST_F(ValidatorFixture, AcceptsOwnedEnvsWithValidActions) { EXPECT_EQ(check({0, 1}, {0, 2}), std::nullopt); }

TEST_F(ValidatorFixture, RejectsEachFault) {
  EXPECT_EQ(check({0}, {0}, "w9", "w9"), RejectCode::kNoSession);
  EXPECT_EQ(check({0}, {0}, "w1", "w2"), RejectCode::kNotOwner);
  EXPECT_EQ(check({}, {}), RejectCode::kMalformed);
  EXPECT_EQ(check({0, 1}, {0}), RejectCode::kMalformed);
  EXPECT_EQ(check({0, 1, 0, 1}, {0, 0, 0, 0}), RejectCode::kOversize);
  EXPECT_EQ(check({7}, {0}), RejectCode::kUnknownEnv);
  EXPECT_EQ(check({2}, {0}), RejectCode::kNotOwner);
  EXPECT_EQ(check({4}, {0}), RejectCode::kNotOwner);  // free, not assigned to w1
  EXPECT_EQ(check({0, 0}, {0, 1}), RejectCode::kMalformed);
  EXPECT_EQ(check({0}, {3}), RejectCode::kBadAction);
  EXPECT_EQ(check({0}, {255}), RejectCode::kBadAction);
}

TEST_F(ValidatorFixture, RejectsStaleSequence) {
  sessions.find("w1")->last_seq = 5;
  EXPECT_EQ(check({0}, {0}, "w1", "w1", 5), RejectCode::kStale);
  EXPECT_EQ(check({0}, {0}, "w1", "w1", 4), RejectCode::kStale);
  EXPECT_EQ(check({0}, {0}, "w1", "w1", 6), std::nullopt);
}

}  // namespace
}  // namespace ans::service
