#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/files.h"
#include "common/geometry.h"
#include "server/motion/model.h"

using namespace ans::motion;

TEST(MotionModel, LocobotMeansMatchThePaperConventions) {
  const MotionModel m = MotionModel::builtin("locobot");
  const Vec3 fwd = m.action(Action::Forward).actuation.mean();
  EXPECT_NEAR(fwd[0], 0.245, 0.002);
  EXPECT_NEAR(fwd[1], -0.002, 0.001);  // stored +0.002 lateral, flipped
  const Vec3 left = m.action(Action::TurnLeft).actuation.mean();
  // Components stored at 348.48 and 349.07 deg are left turns of 11.52 and 10.93 deg; their mixture averages 11.26.
  EXPECT_NEAR(ans::rad2deg(m.action(Action::TurnLeft).actuation.components[0].mean[2]), 11.516, 0.001);
  EXPECT_NEAR(ans::rad2deg(left[2]), 11.26, 0.01);
  EXPECT_NEAR(left[1], 0.0196, 0.001);            // turns move the base ~2 cm sideways
  const Vec3 right = m.action(Action::TurnRight).actuation.mean();
  EXPECT_NEAR(ans::rad2deg(right[2]), -11.09, 0.05);
  EXPECT_NEAR(right[1], -0.0195, 0.001);
  // Odometry errors cancel most of the turns' sideways motion (the encoders think turns are in place).
  EXPECT_NEAR(m.action(Action::TurnLeft).odometry.mean()[1], -0.0196, 0.001);
  EXPECT_EQ(m.action(Action::TurnRight).actuation.components.size(), 1u);
  EXPECT_EQ(m.action(Action::Forward).odometry.components.size(), 2u);
  // Theta variances convert with (pi/180)^2: 0.234 deg^2 -> ~7.1e-5 rad^2.
  EXPECT_NEAR(m.action(Action::TurnRight).actuation.components[0].cov[8], 0.23409985730700858 * std::pow(M_PI / 180, 2), 1e-12);
  EXPECT_NEAR(m.action(Action::Forward).command[0], 0.25, 1e-15);
  EXPECT_THROW(MotionModel::builtin("nope"), ans::Error);
}

TEST(MotionModel, JsonRoundTripKeepsEffects) {
  MotionModel m = MotionModel::builtin("locobot");
  Effect e;
  e.kind = EffectKind::Slip;
  e.actions_mask = 1;
  e.dependency = DependencyType::Categorical;
  e.depends_on = "floor_material";
  e.levels = {"carpet", "tile"};
  e.values = {-0.05, 0.01};
  e.intervals = {-0.06, -0.04, 0.0, 0.02};
  m.effects.push_back(e);
  m.actions[1].fitted_on_steps = 1521;  // a refitted base records its sample size per action
  const auto dir = std::filesystem::temp_directory_path() / "ans_motion_model_test";
  std::filesystem::create_directories(dir);
  m.save(dir / "m.json");
  const MotionModel back = MotionModel::load(dir / "m.json");
  ASSERT_EQ(back.effects.size(), 1u);
  EXPECT_EQ(back.effects[0].label(), "slip/actuation/forward/floor_material");
  EXPECT_EQ(back.effects[0].levels, e.levels);
  EXPECT_EQ(back.effects[0].values, e.values);
  EXPECT_EQ(back.effects[0].intervals, e.intervals);
  EXPECT_EQ(back.actions[1].fitted_on_steps, 1521);
  EXPECT_EQ(back.actions[0].fitted_on_steps, 0);
  EXPECT_EQ(back.to_json(), m.to_json());
  std::filesystem::remove_all(dir);
}

TEST(MotionModel, RejectsBadFilesWithTheirName) {
  const auto dir = std::filesystem::temp_directory_path() / "ans_motion_model_bad";
  std::filesystem::create_directories(dir);
  auto j = MotionModel::builtin("locobot").to_json();
  j["actions"].erase("turn_left");
  ans::write_json_file(dir / "a.json", j);
  try {
    MotionModel::load(dir / "a.json");
    FAIL() << "expected an error";
  } catch (const ans::Error& e) {
    EXPECT_NE(std::string(e.what()).find("a.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("turn_left"), std::string::npos);
  }
  j = MotionModel::builtin("locobot").to_json();
  j["actions"]["forward"]["fitted_on_steps"] = -3;
  ans::write_json_file(dir / "d.json", j);
  try {
    MotionModel::load(dir / "d.json");
    FAIL() << "expected an error";
  } catch (const ans::Error& e) {
    EXPECT_NE(std::string(e.what()).find("fitted_on_steps"), std::string::npos) << e.what();
  }
  j = MotionModel::builtin("locobot").to_json();
  j["effects"] = {{{"effect", "slope"}, {"depends_on", "floor"}}};  // slope must depend on heading
  ans::write_json_file(dir / "b.json", j);
  EXPECT_THROW(MotionModel::load(dir / "b.json"), ans::Error);
  j["effects"] = {{{"effect", "teleport"}}};
  ans::write_json_file(dir / "c.json", j);
  EXPECT_THROW(MotionModel::load(dir / "c.json"), ans::Error);
  EXPECT_THROW(MotionModel::resolve((dir / "missing.json").string()), ans::Error);
  std::filesystem::remove_all(dir);
}

TEST(Effect, SpecTemplateDefaultsToNoEffect) {
  const Effect e = Effect::from_json(nlohmann::json::parse(
      R"({"effect":"backlash","actions":["turn_left","turn_right"],"depends_on":"previous_action"})"));
  EXPECT_EQ(e.dependency, DependencyType::PreviousAction);
  EXPECT_EQ(e.levels.size(), 4u);
  EXPECT_EQ(e.values, std::vector<double>(4, 0.0));
  EXPECT_EQ(e.actions_mask, 0b110);
  EXPECT_FALSE(explanation(EffectKind::Backlash).empty());
  EXPECT_THROW(Effect::from_json(nlohmann::json::parse(R"({"effect":"gain","target":"odometry","depends_on":"v"})")),
               ans::Error);
}
