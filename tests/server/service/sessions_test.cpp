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

// All or nothing (min_count = count): a server short of envs refuses, naming its free envs, and assigns nothing;
// without it a join takes what is there (a first join).
TEST_F(SessionsFixture, MinCountRefusesAPartialGrant) {
  sessions.join("w1", 3);
  const auto r = sessions.join("w2", 2, /*min_count=*/2);
  ASSERT_TRUE(r.rejection);
  EXPECT_EQ(r.rejection->code, RejectCode::kNoCapacity);
  EXPECT_NE(r.rejection->reason.find("asks for at least 2 environments, 1 of 4 free"), std::string::npos)
      << r.rejection->reason;
  EXPECT_EQ(sessions.find("w2"), nullptr);
  EXPECT_EQ(pool.num_free(), 1u);
  EXPECT_EQ(sessions.join("w2", 2).assigned, (std::vector<EnvId>{3}));
  EXPECT_EQ(sessions.join("w3", 2, 3).rejection->code, RejectCode::kMalformed);  // at least 3 of 2
}

// Envs promised to joins still being granted are not free for another: it is refused (saying so) or given the
// rest, never one of those.
TEST_F(SessionsFixture, ReservedEnvsAreNotFree) {
  const auto r = sessions.join("w1", 2, 0, /*reserved=*/4);
  ASSERT_TRUE(r.rejection);
  EXPECT_EQ(r.rejection->code, RejectCode::kNoCapacity);
  EXPECT_NE(r.rejection->reason.find("0 of 4 free (4 more promised to joins in progress)"), std::string::npos)
      << r.rejection->reason;
  EXPECT_EQ(sessions.join("w1", 2, 2, 3).rejection->code, RejectCode::kNoCapacity);  // 1 left, at least 2 asked
  EXPECT_EQ(sessions.join("w1", 3, 0, 3).assigned.size(), 1u);
  EXPECT_EQ(sessions.available(2), 1u);
  EXPECT_EQ(sessions.available(5), 0u);
}

}  // namespace
}  // namespace ans::service
