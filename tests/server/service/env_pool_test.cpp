#include "server/service/env_pool.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace ans::service {
namespace {

EnvPool make_pool(std::size_t k) { return EnvPool(EnvPoolConfig{k, {"a", "b"}}); }

TEST(EnvPool, ScenesRoundRobinAndAllFree) {
  EnvPool p = make_pool(3);
  EXPECT_EQ(p.num_free(), 3u);
  EXPECT_EQ(p.slot(0).scene, "a");
  EXPECT_EQ(p.slot(1).scene, "b");
  EXPECT_EQ(p.slot(2).scene, "a");
}

TEST(EnvPool, AssignsFreeOnesAndRunsShort) {
  EnvPool p = make_pool(3);
  EXPECT_EQ(p.assign("w1", 2), (std::vector<EnvId>{0, 1}));
  EXPECT_EQ(p.assign("w2", 2), (std::vector<EnvId>{2}));
  EXPECT_EQ(p.num_free(), 0u);
  EXPECT_TRUE(p.owns("w1", 1));
  EXPECT_FALSE(p.owns("w2", 1));
  EXPECT_TRUE(p.assign("w3", 1).empty());
}

TEST(EnvPool, ReleaseAllFreesOnlyThatWorker) {
  EnvPool p = make_pool(4);
  p.assign("w1", 2);
  p.assign("w2", 2);
  EXPECT_EQ(p.release_all("w1"), (std::vector<EnvId>{0, 1}));
  EXPECT_EQ(p.num_free(), 2u);
  EXPECT_TRUE(p.owns("w2", 3));
  EXPECT_TRUE(p.release_all("w1").empty());
  EXPECT_EQ(p.assign("w3", 5), (std::vector<EnvId>{0, 1}));
}

TEST(EnvPool, ReleaseOneNeedsOwnership) {
  EnvPool p = make_pool(2);
  p.assign("w1", 2);
  EXPECT_FALSE(p.release("w2", 0));
  EXPECT_TRUE(p.release("w1", 0));
  EXPECT_FALSE(p.release("w1", 0));
  EXPECT_EQ(p.num_free(), 1u);
}

TEST(EnvPool, StartEpisodeChecksSceneAndId) {
  EnvPool p = make_pool(2);
  p.start_episode(0, "b", 42);
  EXPECT_EQ(p.slot(0).scene, "b");
  EXPECT_EQ(p.slot(0).episode_id, 42u);
  p.start_episode(0, "", 43);
  EXPECT_EQ(p.slot(0).scene, "b");
  EXPECT_THROW(p.start_episode(0, "zzz", 1), Error);
  EXPECT_THROW(p.start_episode(9, "a", 1), Error);
  EXPECT_THROW(p.slot(9), Error);
}

TEST(EnvPoolConfig, RejectsEmpty) {
  EXPECT_THROW(EnvPool(EnvPoolConfig{0, {"a"}}), Error);
  EXPECT_THROW(EnvPool(EnvPoolConfig{2, {}}), Error);
  EXPECT_THROW(EnvPool(EnvPoolConfig{2, {""}}), Error);
}

}  // namespace
}  // namespace ans::service
