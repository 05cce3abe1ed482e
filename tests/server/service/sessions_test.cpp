#include "server/service/sessions.h"

#include <gtest/gtest.h>

namespace ans::service {
namespace {

struct SessionsFixture : ::testing::Test {
  EnvPool pool{EnvPoolConfig{4, {"s"}}};
  SessionManager sessions{pool, SessionConfig{3, 2}};
};

TEST_F(SessionsFixture, JoinAssignsAndLeaveReleases) {
  auto r = sessions.join("w1", 2);
  ASSERT_FALSE(r.rejection);
  EXPECT_EQ(r.assigned, (std::vector<EnvId>{0, 1}));
  EXPECT_EQ(sessions.find("w1")->envs, r.assigned);
  EXPECT_EQ(sessions.leave("w1", LeaveReason::kLivelinessLost), r.assigned);
  EXPECT_EQ(pool.num_free(), 4u);
  EXPECT_EQ(sessions.find("w1"), nullptr);
  EXPECT_TRUE(sessions.leave("w1", LeaveReason::kGoodbye).empty());
}

TEST_F(SessionsFixture, NewWorkerGetsReleasedEnvs) {
  sessions.join("w1", 3);
  auto r2 = sessions.join("w2", 3);
  EXPECT_EQ(r2.assigned, (std::vector<EnvId>{3}));
  sessions.leave("w1", LeaveReason::kUnmatched);
  auto r3 = sessions.join("w2", 2);
  EXPECT_EQ(r3.assigned, (std::vector<EnvId>{0, 1}));
  EXPECT_EQ(sessions.find("w2")->envs.size(), 3u);
}

TEST_F(SessionsFixture, RejectsOverCapZeroAndFullTables) {
  EXPECT_EQ(sessions.join("w1", 0).rejection->code, RejectCode::kOversize);
  EXPECT_EQ(sessions.join("w1", 4).rejection->code, RejectCode::kOversize);
  sessions.join("w1", 2);
  EXPECT_EQ(sessions.join("w1", 2).rejection->code, RejectCode::kOversize);  // 2 + 2 > 3
  sessions.join("w2", 2);
  EXPECT_EQ(sessions.join("w3", 1).rejection->code, RejectCode::kNoCapacity);  // max 2 workers
  EXPECT_EQ(sessions.num_workers(), 2u);
  EXPECT_EQ(pool.num_free(), 0u);
}

TEST_F(SessionsFixture, NoFreeEnvRejectsAndCreatesNoSession) {
  SessionManager s(pool, SessionConfig{4, 8});
  s.join("w1", 4);
  auto r = s.join("w2", 1);
  ASSERT_TRUE(r.rejection);
  EXPECT_EQ(r.rejection->code, RejectCode::kNoCapacity);
  EXPECT_EQ(s.find("w2"), nullptr);
}

TEST_F(SessionsFixture, ReleaseOne) {
  sessions.join("w1", 2);
  EXPECT_TRUE(sessions.release("w1", 0));
  EXPECT_FALSE(sessions.release("w1", 0));
  EXPECT_FALSE(sessions.release("w2", 1));
  EXPECT_EQ(sessions.find("w1")->envs, (std::vector<EnvId>{1}));
}

}  // namespace
}  // namespace ans::service
