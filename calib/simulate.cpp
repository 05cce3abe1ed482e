#include "calib/simulate.h"

namespace ans::calib {

MeasurementLog simulate(const motion::MotionModel& model, const MeasurementLog& like, uint64_t seed) {
  MeasurementLog out = like;
  const motion::BoundModel b = model.bind(like.schema);
  for (size_t e = 0; e < out.episodes.size(); ++e) {
    const LogEpisode& ep = out.episodes[e];
    Rng rng = make_rng(seed, e);
    motion::EpisodeState st;
    b.reset_episode(st, rng);
    for (int r = ep.first_row + 1; r < ep.first_row + ep.num_rows; ++r) {
      LogRow& prev = out.rows[static_cast<size_t>(r - 1)];
      LogRow& row = out.rows[static_cast<size_t>(r)];
      Step s;
      s.row = r;
      s.action = row.action;
      s.previous = prev.action;
      s.heading_rad = prev.T_world_robot.theta;
      const motion::StepContext ctx = context(out, s);
      const Pose2 u = b.sample_actuation(ctx, st, rng);
      const Pose2 o = b.sample_odometry(ctx, u, st, rng);
      row.T_world_robot = prev.T_world_robot * u;
      row.T_odom_robot = prev.T_odom_robot * o;
    }
  }
  return out;
}

}  // namespace ans::calib
