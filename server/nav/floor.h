#pragma once
// Floor detection: which height is "the floor" of a scene, for the top-down maps (multi-floor meshes: the floor of
// the start position).
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "server/scene/mesh.h"

namespace ans::nav {

struct FloorOptions {
  double max_slope_deg = 25.0;  // upward faces within this of +z are walkable surfaces
  double bin_m = 0.05;          // height histogram bin
  double min_area_m2 = 0.5;     // a floor candidate has at least this much walkable area
  bool two_sided = false;       // also walk on downward-wound faces (for meshes with flipped floor winding)
  void validate() const;
};

// Where the episode starts. Without xy: the candidate with the largest area. With xy only: the lowest candidate
// with a walkable surface under xy (tables and beds are higher than the floor below them; on a multi-floor mesh this
// is the ground floor). With xy and z (habitat start positions lie on the floor): the highest candidate under xy
// at most z + 0.5 m.
struct FloorQuery {
  std::optional<Eigen::Vector2d> start_xy;
  std::optional<double> start_z;
};

// Whether the triangle (a, b, c), counter-clockwise seen from above, is a walkable surface under these options.
bool is_walkable_face(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                      const FloorOptions& options);

struct FloorCandidate {
  double z = 0.0;        // metres, area-weighted mean height of the peak
  double area_m2 = 0.0;  // walkable area at that height
};

// Walkable-surface heights, largest area first.
std::vector<FloorCandidate> floor_candidates(const scene::Mesh& mesh, const FloorOptions& options = {});

// Throws ans::Error naming mesh.source when no floor can be found (no upward surface, or none under start_xy).
double find_floor_height(const scene::Mesh& mesh, const FloorQuery& query = {}, const FloorOptions& options = {});

}  // namespace ans::nav
