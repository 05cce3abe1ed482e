// `diagnose` on logs of a real differential-drive robot with wheel encoders and OptiTrack truth (the OptiOdom
// runs, tests/calib/data/optiodom): the base is refitted from half of the June 2020 sessions, the diagnosis runs on
// the other half. Unlike MRCLAM (commands as odometry), here the odometry is what the wheels measured, so a change
// the encoders see (seen), one they do not (unseen) and a wrong odometry conversion (odometry) are physically
// distinct.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "calib/diagnose.h"
#include "tests/calib/claims.h"
#include "tests/calib/planted.h"

using namespace ans;
using namespace ans::calib;
using namespace ans::calib::planted;

namespace {

std::string fixture(const std::string& name) {
  return std::string(ANS_SOURCE_DIR) + "/tests/calib/data/optiodom/" + name;
}

const motion::MotionModel& base_from_the_even_sessions() {
  static const motion::MotionModel base = refit_base_of(fixture("optiodom_base.csv.gz"));
  return base;
}

Diagnosis diagnose_planted(const Plant& plant, uint32_t seed, int max_effects) {
  return planted::diagnose_planted(plant, seed, max_effects, fixture("optiodom_test.csv.gz"),
                                   base_from_the_even_sessions());
}

}  // namespace

// Without a plant, what the odd sessions hold that the even ones' per-action base does not is the speed each
// session was driven at: a change the encoders measured (seen), by session, never by a drawn decoy column.
TEST(RealEncoderLogs, TheOtherSessionsDifferInWhatTheEncodersSawAndNoDecoyIsNamed) {
  const Plant null = plants().back();
  ASSERT_EQ(null.name, "null");
  const Diagnosis d = diagnose_planted(null, 21, 1);
  ASSERT_TRUE(d.missing_effect_found) << d.conclusion;
  const motion::Effect& e = d.fitted.effects.back();
  const Claim c = claim_of(e);
  EXPECT_EQ(c.channel, "seen") << e.label();
  const auto [named, decoy, got] = judge(null, d);
  EXPECT_FALSE(decoy) << got;
  EXPECT_LT(d.ladder[1].heldout_nll_per_step, d.ladder[0].heldout_nll_per_step);
  print_ladder(d);
}

// The plants of the MRCLAM tests (a carpet slip the wheels do not see, a payload's pull, a motor gain with battery
// voltage that the encoders see, an odometry that over-reports turns as a wrong track width would, and nothing),
// over ANS_ENC_SEEDS draws of the columns (default 1), ANS_ENC_RUNGS rungs (default 2), ANS_ENC_PLANTS (default:
// the slip and the turn gain, to keep CI short; "all"); ANS_ENC_TABLE=1 prints docs/CALIBRATION.md's table.
TEST(RealEncoderLogs, CausesPlantedInEachChannelAreNamedAndNoDecoyIs) {
  const int seeds = env_int("ANS_ENC_SEEDS", 1), max_rungs = env_int("ANS_ENC_RUNGS", 2);
  const bool table = env_int("ANS_ENC_TABLE", 0) != 0;
  int right = 0, runs = 0;
  for (const Plant& plant : plants()) {
    if (!chosen("ANS_ENC_PLANTS", "carpet_slip,odometry_turn_gain", plant)) continue;
    for (int s = 0; s < seeds; ++s) {
      const Diagnosis d = diagnose_planted(plant, 31 + static_cast<uint32_t>(s), max_rungs);
      ++runs;
      right += expect_named_right(plant, s, d, table);
    }
  }
  std::printf("real encoder logs, planted causes named right: %d / %d\n", right, runs);
}
