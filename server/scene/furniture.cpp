#include "server/scene/furniture.h"

#include <algorithm>
#include <cmath>

#include "server/scene/random.h"

namespace ans::scene {

namespace {

constexpr double kCell = Layout::kCell;

// A part of a piece of furniture in its local frame: footprint [0, w] x [0, d], back side at y = d.
struct Part {
  Eigen::Vector3d lo, hi;
  std::string material;
  bool bottom = false;  // raised parts show their underside
};

struct Piece {
  std::string kind;
  double w = 1, d = 1;
  std::vector<Part> parts;
};

Piece table(const std::string& kind, double w, double d, double h, const std::string& mat) {
  Piece p{kind, w, d, {}};
  p.parts.push_back({{0, 0, h - 0.04}, {w, d, h}, mat, true});
  const double l = 0.05, in = 0.03;
  for (double x : {in, w - in - l})
    for (double y : {in, d - in - l}) p.parts.push_back({{x, y, 0}, {x + l, y + l, h - 0.04}, mat});
  return p;
}

Piece chair() {
  Piece p = table("chair", 0.45, 0.45, 0.46, "furniture_chair");
  p.parts.push_back({{0, 0.4, 0.46}, {0.45, 0.45, 0.9}, "furniture_chair"});
  return p;
}

Piece box(const std::string& kind, double w, double d, double h, const std::string& mat) {
  return Piece{kind, w, d, {{{0, 0, 0}, {w, d, h}, mat}}};
}

Piece bed(Rng& rng) {
  const double w = uniform(rng, 1.0, 1.8), d = uniform(rng, 2.0, 2.1);
  Piece p{"bed", w, d, {}};
  p.parts.push_back({{0, 0, 0}, {w, d - 0.06, 0.3}, "furniture_bed"});
  p.parts.push_back({{0.03, 0.03, 0.3}, {w - 0.03, d - 0.09, 0.52}, "bed_mattress"});
  p.parts.push_back({{0, d - 0.06, 0}, {w, d, 1.0}, "furniture_bed"});
  return p;
}

Piece sofa(Rng& rng, double w) {
  const double d = uniform(rng, 0.8, 0.95);
  Piece p{w < 1.2 ? "armchair" : "sofa", w, d, {}};
  p.parts.push_back({{0, 0, 0}, {w, d, 0.42}, "furniture_sofa"});
  p.parts.push_back({{0, d - 0.2, 0.42}, {w, d, 0.85}, "furniture_sofa"});
  p.parts.push_back({{0, 0, 0.42}, {0.15, d - 0.2, 0.62}, "furniture_sofa"});
  p.parts.push_back({{w - 0.15, 0, 0.42}, {w, d - 0.2, 0.62}, "furniture_sofa"});
  return p;
}

Piece shelf(Rng& rng) {
  const double w = uniform(rng, 0.8, 1.6), d = uniform(rng, 0.3, 0.4), h = uniform(rng, 1.6, 2.0);
  Piece p{"shelf", w, d, {}};
  p.parts.push_back({{0, 0, 0}, {0.02, d, h}, "furniture_shelf"});
  p.parts.push_back({{w - 0.02, 0, 0}, {w, d, h}, "furniture_shelf"});
  p.parts.push_back({{0.02, d - 0.01, 0}, {w - 0.02, d, h}, "furniture_shelf"});
  const int boards = uniform_int(rng, 4, 5);
  for (int k = 0; k < boards; ++k) {
    const double z = k * (h - 0.02) / (boards - 1);
    p.parts.push_back({{0.02, 0, z}, {w - 0.02, d - 0.01, z + 0.02}, "furniture_shelf", true});
  }
  return p;
}

Piece counter(Rng& rng, double ceiling) {
  const double w = uniform(rng, 1.6, 3.0);
  Piece p{"counter", w, 0.62, {}};
  p.parts.push_back({{0, 0.02, 0}, {w, 0.62, 0.86}, "furniture_cabinet"});
  p.parts.push_back({{0, 0, 0.86}, {w, 0.62, 0.9}, "furniture_counter", true});
  p.parts.push_back({{0, 0.27, 1.45}, {w, 0.62, std::min(2.15, ceiling - 0.1)}, "furniture_cabinet", true});
  return p;
}

Piece toilet() {
  Piece p{"toilet", 0.4, 0.65, {}};
  p.parts.push_back({{0.02, 0, 0}, {0.38, 0.5, 0.42}, "furniture_ceramic"});
  p.parts.push_back({{0, 0.5, 0}, {0.4, 0.65, 0.8}, "furniture_ceramic"});
  return p;
}

Piece rug(const std::string& kind, double w, double d) {
  return Piece{kind, w, d, {{{0, 0, 0}, {w, d, 0.01}, "rug_wool"}}};
}

Piece tv_stand(Rng& rng) {
  const double w = uniform(rng, 1.2, 1.8);
  Piece p{"tv_stand", w, 0.42, {}};
  p.parts.push_back({{0, 0, 0}, {w, 0.42, 0.5}, "furniture_cabinet"});
  p.parts.push_back({{0.15, 0.3, 0.5}, {w - 0.15, 0.35, 1.1}, "furniture_tv", true});
  return p;
}

// Local (x, y) in [0,w]x[0,d] -> world, with the back (y = d) toward `back`: 0 +y, 1 -y, 2 +x, 3 -x.
Eigen::Vector2d to_world(double x, double y, const Piece& p, int back, const Eigen::Vector2d& origin) {
  switch (back) {
    case 0: return origin + Eigen::Vector2d(x, y);
    case 1: return origin + Eigen::Vector2d(p.w - x, p.d - y);
    case 2: return origin + Eigen::Vector2d(y, p.w - x);
    default: return origin + Eigen::Vector2d(p.d - y, x);
  }
}

Eigen::Vector2d extent(const Piece& p, int back) {
  return back < 2 ? Eigen::Vector2d(p.w, p.d) : Eigen::Vector2d(p.d, p.w);
}

class Furnisher {
 public:
  Furnisher(const Layout& L, const FurnishParams& P, std::vector<uint8_t>& occ, MeshBuilder& b, Rng& rng)
      : L_(L), P_(P), occ_(occ), b_(b), rng_(rng) {}

  void room(const Room& r) {
    room_ = r.id;
    room_cells_ = 0;
    obstacle_cells_ = 0;
    for (const auto& rc : r.rects) room_cells_ += (rc.x1 - rc.x0) * (rc.y1 - rc.y0);
    const double area = r.area_m2;
    const double k = P_.density;
    auto n = [&](double per_room) { return static_cast<int>(std::floor(per_room * k + uniform01(rng_))); };
    switch (r.type) {
      case RoomType::Living:
        if (chance(rng_, 0.8 * std::min(1.0, k)))
          free_place(rug("rug", uniform(rng_, 1.6, 3.0), uniform(rng_, 1.2, 2.2)), 0.0, true);
        wall_place(sofa(rng_, uniform(rng_, 1.6, 2.4)));
        for (int i = 0; i < n(1.0); ++i) wall_place(sofa(rng_, uniform(rng_, 0.75, 0.9)));
        free_place(table("coffee_table", uniform(rng_, 0.9, 1.2), uniform(rng_, 0.5, 0.6), 0.42, "furniture_table"),
                   0.45);
        wall_place(tv_stand(rng_));
        for (int i = 0; i < n(1.2); ++i) wall_place(shelf(rng_));
        if (chance(rng_, 0.5)) free_place(box("pouf", 0.5, 0.5, 0.15, "furniture_sofa"), 0.3);
        if (area > 25 && chance(rng_, 0.5)) free_place(box("column", 0.4, 0.4, P_.ceiling_m, "column_concrete"), 0.6);
        break;
      case RoomType::Bedroom:
        wall_place(bed(rng_));
        wall_place(box("wardrobe", uniform(rng_, 1.0, 2.0), 0.6, uniform(rng_, 1.9, 2.2), "furniture_wardrobe"));
        for (int i = 0; i < n(1.5); ++i) wall_place(box("nightstand", 0.45, 0.4, 0.55, "furniture_cabinet"));
        if (chance(rng_, 0.5)) desk_with_chair();
        if (chance(rng_, 0.6 * std::min(1.0, k)))
          free_place(rug("rug", uniform(rng_, 1.2, 2.0), uniform(rng_, 0.8, 1.4)), 0.0, true);
        break;
      case RoomType::Kitchen:
        wall_place(counter(rng_, P_.ceiling_m));
        if (chance(rng_, 0.5)) wall_place(counter(rng_, P_.ceiling_m));
        if (area > 9) table_with_chairs(uniform(rng_, 0.9, 1.4), uniform(rng_, 0.7, 0.9));
        break;
      case RoomType::Dining:
        table_with_chairs(uniform(rng_, 1.4, 2.0), uniform(rng_, 0.8, 1.0));
        for (int i = 0; i < n(1.0); ++i) wall_place(shelf(rng_));
        break;
      case RoomType::Bathroom:
        wall_place(box("bathtub", uniform(rng_, 1.5, 1.7), uniform(rng_, 0.7, 0.8), 0.55, "furniture_ceramic"));
        wall_place(toilet());
        wall_place(box("sink_cabinet", 0.6, 0.45, 0.85, "furniture_cabinet"));
        if (chance(rng_, 0.7)) free_place(rug("bath_mat", 0.8, 0.5), 0.0, true);
        break;
      case RoomType::Office:
        for (int i = 0; i < std::max(1, static_cast<int>(area / 7.0 * k)); ++i) desk_with_chair();
        for (int i = 0; i < n(1.0); ++i) wall_place(box("filing_cabinet", 0.5, 0.6, 1.2, "furniture_cabinet"));
        for (int i = 0; i < n(0.8); ++i) wall_place(shelf(rng_));
        if (area > 30)
          for (int i = 0; i < 2; ++i) free_place(box("column", 0.5, 0.5, P_.ceiling_m, "column_concrete"), 0.6);
        break;
      case RoomType::Meeting:
        table_with_chairs(uniform(rng_, 2.0, 3.2), uniform(rng_, 1.0, 1.3));
        for (int i = 0; i < n(0.8); ++i) wall_place(box("sideboard", 1.2, 0.45, 0.8, "furniture_cabinet"));
        break;
      case RoomType::Corridor:
        if (chance(rng_, 0.4 * std::min(1.0, k)))
          free_place(rug("carpet_runner", 0.8, uniform(rng_, 2.0, 4.0)), 0.0, true);
        if (area > 12 && chance(rng_, 0.4)) wall_place(box("bench", 1.2, 0.4, 0.45, "furniture_table"));
        break;
      case RoomType::Storage:
        for (int i = 0; i < std::max(1, n(2.0)); ++i) wall_place(shelf(rng_));
        break;
    }
  }

  std::vector<FurnitureItem> items;

 private:
  bool budget_left() const { return obstacle_cells_ < 0.35 * room_cells_; }

  // Cells [i0, i1) x [j0, j1) covered by a world footprint (by cell centres).
  struct CellBox {
    int i0, j0, i1, j1;
  };
  CellBox cells_of(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) const {
    return {static_cast<int>(std::ceil(lo.x() / kCell - 0.5)), static_cast<int>(std::ceil(lo.y() / kCell - 0.5)),
            static_cast<int>(std::floor(hi.x() / kCell - 0.5)) + 1,
            static_cast<int>(std::floor(hi.y() / kCell - 0.5)) + 1};
  }
  // flat: rugs may lie on reserved door zones; `margin` cells around must hold no wall or obstacle.
  bool fits(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, bool flat, double margin) const {
    const CellBox c = cells_of(lo, hi);
    const int m = static_cast<int>(std::ceil(margin / kCell));
    for (int j = c.j0 - m; j < c.j1 + m; ++j) {
      for (int i = c.i0 - m; i < c.i1 + m; ++i) {
        const bool inside = i >= c.i0 && i < c.i1 && j >= c.j0 && j < c.j1;
        const int lab = L_.label(i, j);
        if (lab < 0) return false;
        const uint8_t o = occ_[static_cast<size_t>(j) * L_.nx + i];
        if (o == kWall || o == kObstacle) return false;
        if (inside && (lab != room_ || (!flat && o == kReserved))) return false;
      }
    }
    return true;
  }

  Eigen::Vector2d random_point() {
    const Room& r = L_.rooms[static_cast<size_t>(room_)];
    const auto& rc = pick(rng_, r.rects);
    return {uniform(rng_, rc.x0, rc.x1) * kCell, uniform(rng_, rc.y0, rc.y1) * kCell};
  }

  void emit(const Piece& p, int back, const Eigen::Vector2d& origin, bool flat) {
    FurnitureItem item{p.kind, room_, Eigen::Vector3d::Constant(1e9), Eigen::Vector3d::Constant(-1e9), false};
    for (const Part& part : p.parts) {
      const Eigen::Vector2d a = to_world(part.lo.x(), part.lo.y(), p, back, origin);
      const Eigen::Vector2d c = to_world(part.hi.x(), part.hi.y(), p, back, origin);
      const Eigen::Vector3d lo(std::min(a.x(), c.x()), std::min(a.y(), c.y()), part.lo.z());
      const Eigen::Vector3d hi(std::max(a.x(), c.x()), std::max(a.y(), c.y()), part.hi.z());
      b_.add_box(lo, hi, P_.material(part.material), part.bottom,
                 part.material == "rug_wool" ? std::max(p.w, p.d) : 0.6);
      item.lo = item.lo.cwiseMin(lo);
      item.hi = item.hi.cwiseMax(hi);
      if (!flat && hi.z() > kObstacleMinZ && lo.z() < kObstacleMaxZ) {
        item.obstacle = true;
        const CellBox cb = cells_of(lo.head<2>(), hi.head<2>());
        for (int j = std::max(0, cb.j0); j < std::min(L_.ny, cb.j1); ++j)
          for (int i = std::max(0, cb.i0); i < std::min(L_.nx, cb.i1); ++i) {
            uint8_t& o = occ_[static_cast<size_t>(j) * L_.nx + i];
            if (o != kObstacle && o != kWall) ++obstacle_cells_;
            if (o != kWall) o = kObstacle;
          }
      }
    }
    items.push_back(item);
  }

  // Free-standing: `clearance` metres around must stay walkable.
  bool free_place(const Piece& p, double clearance, bool flat = false) {
    if (!flat && !budget_left()) return false;
    for (int attempt = 0; attempt < 40; ++attempt) {
      const int back = uniform_int(rng_, 0, 3);
      const Eigen::Vector2d e = extent(p, back);
      const Eigen::Vector2d lo = random_point() - e / 2;
      if (fits(lo, lo + e, flat, clearance)) {
        emit(p, back, lo, flat);
        return true;
      }
    }
    return false;
  }

  // Against a wall: start anywhere, slide toward the back until blocked; 0.5 m in front must stay free.
  bool wall_place(const Piece& p, Eigen::Vector2d* placed_lo = nullptr, int* placed_back = nullptr) {
    if (!budget_left()) return false;
    for (int attempt = 0; attempt < 40; ++attempt) {
      const int back = uniform_int(rng_, 0, 3);
      const Eigen::Vector2d e = extent(p, back);
      const Eigen::Vector2d dir = back == 0   ? Eigen::Vector2d(0, 1)
                                  : back == 1 ? Eigen::Vector2d(0, -1)
                                  : back == 2 ? Eigen::Vector2d(1, 0)
                                              : Eigen::Vector2d(-1, 0);
      Eigen::Vector2d lo = random_point() - e / 2;
      if (!fits(lo, lo + e, false, 0.0)) continue;
      for (int step = 0; step < 400 && fits(lo + dir * kCell, lo + e + dir * kCell, false, 0.0); ++step)
        lo += dir * kCell;
      // The front strip (0.5 m deep) must be free so the piece is usable and does not wall off the room.
      Eigen::Vector2d flo = lo, fhi = lo + e;
      if (back == 0)
        flo.y() -= 0.5, fhi.y() = lo.y();
      else if (back == 1)
        fhi.y() += 0.5, flo.y() = lo.y() + e.y();
      else if (back == 2)
        flo.x() -= 0.5, fhi.x() = lo.x();
      else
        fhi.x() += 0.5, flo.x() = lo.x() + e.x();
      if (!fits(flo, fhi, true, 0.0)) continue;
      emit(p, back, lo, false);
      if (placed_lo) *placed_lo = lo;
      if (placed_back) *placed_back = back;
      return true;
    }
    return false;
  }

  void desk_with_chair() {
    const Piece desk = table("desk", uniform(rng_, 1.2, 1.6), uniform(rng_, 0.6, 0.75), 0.74, "furniture_desk");
    Eigen::Vector2d lo;
    int back = 0;
    if (!wall_place(desk, &lo, &back)) return;
    // The chair in front of the desk, its back away from the desk.
    const Piece c = chair();
    const Eigen::Vector2d mid = to_world(desk.w / 2, -0.3, desk, back, lo);
    const int chair_back = back ^ 1;  // opposite direction
    const Eigen::Vector2d ce = extent(c, chair_back);
    if (fits(mid - ce / 2, mid + ce / 2, false, 0.0)) emit(c, chair_back, mid - ce / 2, false);
  }

  void table_with_chairs(double w, double d) {
    if (!budget_left()) return;
    const Piece t = table("table", w, d, uniform(rng_, 0.72, 0.76), "furniture_table");
    const Piece c = chair();
    for (int attempt = 0; attempt < 40; ++attempt) {
      const Eigen::Vector2d e(w, d);  // tables stay aligned with x
      const Eigen::Vector2d lo = random_point() - e / 2;
      if (!fits(lo - Eigen::Vector2d::Constant(0.55), lo + e + Eigen::Vector2d::Constant(0.55), false, 0.35)) continue;
      emit(t, 0, lo, false);
      const int per_side = std::max(1, static_cast<int>(w / 0.65));
      for (int k = 0; k < per_side; ++k) {
        const double x = lo.x() + (k + 0.5) * w / per_side - 0.225;
        emit(c, 1, {x, lo.y() - 0.5}, false);       // south side, back to -y
        emit(c, 0, {x, lo.y() + d + 0.05}, false);  // north side, back to +y
      }
      return;
    }
  }

  const Layout& L_;
  const FurnishParams& P_;
  std::vector<uint8_t>& occ_;
  MeshBuilder& b_;
  Rng& rng_;
  int room_ = -1;
  long room_cells_ = 0, obstacle_cells_ = 0;
};

}  // namespace

std::vector<FurnitureItem> furnish(const Layout& layout, const FurnishParams& params, std::vector<uint8_t>& occupancy,
                                   MeshBuilder& builder, Rng& rng) {
  Furnisher f(layout, params, occupancy, builder, rng);
  if (params.density > 0.0)
    for (const Room& r : layout.rooms) f.room(r);
  return std::move(f.items);
}

}  // namespace ans::scene
