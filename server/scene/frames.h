#pragma once
// Frame conventions between scene files / habitat datasets and the ans world frame (x east, y north, z up, metres).
//
// Y-up files (glTF, Gibson and Matterport3D as habitat ships them; habitat-lab episode positions):
//   world = (x, -z, y)        file = (X, Z, -Y) for world (X, Y, Z)
// This is a +90 deg rotation about x (a proper rotation, det +1), so triangle winding and handedness are kept and a
// heading measured counter-clockwise from +x in the world is measured counter-clockwise about +y in the file.
// habitat's agent looks along its local -z; its yaw is a rotation about +y. With the mapping above the agent's
// forward -z becomes world +y (north) at yaw 0, so world heading theta = yaw + pi/2 (see episodes.h).
#include <Eigen/Core>

namespace ans::scene {

enum class UpAxis { Y, Z };

inline Eigen::Vector3d y_up_to_world(const Eigen::Vector3d& p) { return {p.x(), -p.z(), p.y()}; }
inline Eigen::Vector3d world_to_y_up(const Eigen::Vector3d& p) { return {p.x(), p.z(), -p.y()}; }
inline Eigen::Vector3f y_up_to_world(const Eigen::Vector3f& p) { return {p.x(), -p.z(), p.y()}; }
inline Eigen::Vector3f world_to_y_up(const Eigen::Vector3f& p) { return {p.x(), p.z(), -p.y()}; }

}  // namespace ans::scene
