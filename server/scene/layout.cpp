#include "server/scene/layout.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <unordered_map>

#include "common/error.h"
#include "server/scene/random.h"

namespace ans::scene {

const char* to_string(RoomType type) {
  switch (type) {
    case RoomType::Living: return "living_room";
    case RoomType::Bedroom: return "bedroom";
    case RoomType::Kitchen: return "kitchen";
    case RoomType::Bathroom: return "bathroom";
    case RoomType::Dining: return "dining_room";
    case RoomType::Office: return "office";
    case RoomType::Meeting: return "meeting_room";
    case RoomType::Corridor: return "corridor";
    case RoomType::Storage: return "storage";
  }
  return "room";
}

std::vector<std::pair<double, double>> Wall::solid_pieces() const {
  std::vector<std::pair<double, double>> out;
  double a = s0 - thickness_m / 2;
  for (const auto& [o0, o1] : openings) {
    if (o0 > a) out.emplace_back(a, o0);
    a = o1;
  }
  const double end = s1 + thickness_m / 2;
  if (end > a) out.emplace_back(a, end);
  return out;
}

std::vector<uint8_t> Layout::wall_mask() const {
  std::vector<uint8_t> mask(static_cast<size_t>(nx) * ny, 0);
  for (const Wall& w : walls) {
    for (const auto& [a, b] : w.solid_pieces()) {
      // Footprint [a, b] along the wall x [coord - t/2, coord + t/2] across it; mark cells by their centres.
      const double c0 = w.coord - w.thickness_m / 2, c1 = w.coord + w.thickness_m / 2;
      auto range = [](double lo, double hi, int n) {
        return std::pair<int, int>{std::max(0, static_cast<int>(std::ceil(lo / kCell - 0.5))),
                                   std::min(n - 1, static_cast<int>(std::floor(hi / kCell - 0.5)))};
      };
      const auto [i0, i1] = w.along_x ? range(a, b, nx) : range(c0, c1, nx);
      const auto [j0, j1] = w.along_x ? range(c0, c1, ny) : range(a, b, ny);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) mask[static_cast<size_t>(j) * nx + i] = 1;
    }
  }
  return mask;
}

namespace {

using Rect = Room::Rect;
constexpr double kCell = Layout::kCell;
int to_cells(double m) { return static_cast<int>(std::lround(m / kCell)); }

struct Part {
  Rect r;
  bool corridor = false;
  int split_axis = -1;  // -1 free, 0 only cut along x (vertical cut line), 1 only along y
  int room = -1;
};

bool rects_touch(const Rect& a, const Rect& b) {
  const bool vx = (a.x1 == b.x0 || b.x1 == a.x0) && std::min(a.y1, b.y1) - std::max(a.y0, b.y0) > 0;
  const bool vy = (a.y1 == b.y0 || b.y1 == a.y0) && std::min(a.x1, b.x1) - std::max(a.x0, b.x0) > 0;
  return vx || vy;
}

bool union_is_rect(const Rect& a, const Rect& b) {
  return (a.y0 == b.y0 && a.y1 == b.y1 && (a.x1 == b.x0 || b.x1 == a.x0)) ||
         (a.x0 == b.x0 && a.x1 == b.x1 && (a.y1 == b.y0 || b.y1 == a.y0));
}

std::vector<Eigen::Vector2d> trace_polygon(const Layout& L, int room) {
  // Directed boundary edges with the room on the left, keyed by start grid vertex.
  std::unordered_map<int64_t, int64_t> next;
  const int64_t W = L.nx + 1;
  auto key = [&](int i, int j) { return static_cast<int64_t>(j) * W + i; };
  for (const Rect& r : L.rooms[static_cast<size_t>(room)].rects) {
    for (int j = r.y0; j < r.y1; ++j) {
      for (int i = r.x0; i < r.x1; ++i) {
        if (L.label(i, j - 1) != room) next[key(i, j)] = key(i + 1, j);
        if (L.label(i + 1, j) != room) next[key(i + 1, j)] = key(i + 1, j + 1);
        if (L.label(i, j + 1) != room) next[key(i + 1, j + 1)] = key(i, j + 1);
        if (L.label(i - 1, j) != room) next[key(i, j + 1)] = key(i, j);
      }
    }
  }
  std::vector<Eigen::Vector2i> pts;
  if (next.empty()) return {};
  const int64_t start = std::min_element(next.begin(), next.end())->first;
  int64_t v = start;
  for (size_t guard = 0; guard <= next.size(); ++guard) {
    pts.emplace_back(static_cast<int>(v % W), static_cast<int>(v / W));
    v = next.at(v);
    if (v == start) break;
  }
  std::vector<Eigen::Vector2d> poly;
  const size_t n = pts.size();
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector2i d0 = pts[k] - pts[(k + n - 1) % n], d1 = pts[(k + 1) % n] - pts[k];
    if (d0.x() * d1.y() - d0.y() * d1.x() != 0) poly.push_back(pts[k].cast<double>() * kCell);  // keep corners
  }
  return poly;
}

double polygon_area(const std::vector<Eigen::Vector2d>& p) {
  double a = 0.0;
  for (size_t k = 0; k < p.size(); ++k) {
    const auto& u = p[k];
    const auto& v = p[(k + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return 0.5 * a;
}

void assign_types(Layout& L, Rng& rng, const std::vector<bool>& is_corridor) {
  std::vector<int> order;
  for (const Room& r : L.rooms)
    if (!is_corridor[static_cast<size_t>(r.id)]) order.push_back(r.id);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return L.rooms[a].area_m2 > L.rooms[b].area_m2; });
  for (Room& r : L.rooms)
    if (is_corridor[static_cast<size_t>(r.id)]) r.type = RoomType::Corridor;
  const size_t n = order.size();
  for (size_t k = 0; k < n; ++k) {
    Room& r = L.rooms[static_cast<size_t>(order[k])];
    if (L.office) {
      if (k == 0 && n > 2)
        r.type = chance(rng, 0.5) ? RoomType::Meeting : RoomType::Office;
      else if (k + 1 == n && n > 3)
        r.type = chance(rng, 0.5) ? RoomType::Storage : RoomType::Bathroom;
      else
        r.type = RoomType::Office;
    } else {
      if (k == 0)
        r.type = RoomType::Living;
      else if (k + 1 == n && n >= 3)
        r.type = RoomType::Bathroom;
      else if (k == 1 && n >= 3)
        r.type = RoomType::Kitchen;
      else if (k == 2 && n >= 6)
        r.type = RoomType::Dining;
      else if (r.area_m2 < 5.0)
        r.type = RoomType::Storage;
      else
        r.type = RoomType::Bedroom;
    }
  }
}

bool try_layout(const LayoutParams& P, Rng& rng, Layout& L) {
  L = Layout{};
  L.office = P.office;
  const int n_rooms = std::clamp(P.rooms, 1, 12);
  const double min_side = 1.8;
  // Walls take roughly 10 cm per metre of wall; aim the gross footprint a little above the target.
  const double gross = P.target_area_m2 * (1.06 + 0.02 * n_rooms);
  const bool l_shape = n_rooms >= 2 && chance(rng, 0.35);
  const double fx = l_shape ? uniform(rng, 0.3, 0.5) : 0.0, fy = l_shape ? uniform(rng, 0.3, 0.5) : 0.0;
  const double aspect = uniform(rng, 1.0, 1.7);
  const double full = gross / (1.0 - fx * fy);
  const int W = std::max(to_cells(min_side), to_cells(std::sqrt(full * aspect)));
  const int H = std::max(to_cells(min_side), to_cells(full / (W * kCell)));
  std::vector<Part> parts;
  if (l_shape) {
    const int cw = to_cells(fx * W * kCell), ch = to_cells(fy * H * kCell);
    parts.push_back({{0, 0, W - cw, H}});
    parts.push_back({{W - cw, 0, W, H - ch}});
  } else {
    parts.push_back({{0, 0, W, H}});
  }
  const int min_c = to_cells(min_side);

  // A corridor along the long axis of the largest part, rooms cut perpendicular to it so they reach it.
  const bool want_corridor = (P.office && n_rooms >= 4) || (n_rooms >= 6 && chance(rng, 0.6));
  if (want_corridor) {
    Part& big = parts[0];
    const bool long_x = (big.r.x1 - big.r.x0) >= (big.r.y1 - big.r.y0);
    const int across = long_x ? big.r.y1 - big.r.y0 : big.r.x1 - big.r.x0;
    const int cwid = to_cells(uniform(rng, 1.2, P.office ? 2.0 : 1.6));
    if (across >= cwid + 2 * min_c) {
      const int lo = min_c, hi = across - cwid - min_c;
      const int off = lo + static_cast<int>(uniform01(rng) * (hi - lo));
      const Rect r = big.r;
      const int axis = long_x ? 0 : 1;
      Part a, c, b;
      if (long_x) {
        a.r = {r.x0, r.y0, r.x1, r.y0 + off};
        c.r = {r.x0, r.y0 + off, r.x1, r.y0 + off + cwid};
        b.r = {r.x0, r.y0 + off + cwid, r.x1, r.y1};
      } else {
        a.r = {r.x0, r.y0, r.x0 + off, r.y1};
        c.r = {r.x0 + off, r.y0, r.x0 + off + cwid, r.y1};
        b.r = {r.x0 + off + cwid, r.y0, r.x1, r.y1};
      }
      a.split_axis = b.split_axis = axis;
      c.corridor = true;
      parts[0] = a;
      parts.push_back(c);
      parts.push_back(b);
    }
  }
  const bool merge_l = n_rooms >= 3 && chance(rng, 0.4);
  const size_t target = static_cast<size_t>(n_rooms + (merge_l ? 1 : 0));

  // BSP: always cut the largest splittable part.
  while (parts.size() < target) {
    int best = -1;
    long best_area = 0;
    for (size_t k = 0; k < parts.size(); ++k) {
      const Part& p = parts[k];
      if (p.corridor) continue;
      const int w = p.r.x1 - p.r.x0, h = p.r.y1 - p.r.y0;
      const bool ok = (p.split_axis != 1 && w >= 2 * min_c) || (p.split_axis != 0 && h >= 2 * min_c);
      if (ok && static_cast<long>(w) * h > best_area) best = static_cast<int>(k), best_area = static_cast<long>(w) * h;
    }
    if (best < 0) break;
    Part p = parts[static_cast<size_t>(best)];
    const int w = p.r.x1 - p.r.x0, h = p.r.y1 - p.r.y0;
    bool cut_x;  // cut line perpendicular to x
    if (p.split_axis == 0)
      cut_x = true;
    else if (p.split_axis == 1)
      cut_x = false;
    else
      cut_x = (w >= 2 * min_c) && (h < 2 * min_c || w > h || (w == h && chance(rng, 0.5)));
    const int len = cut_x ? w : h;
    const int at = std::clamp(static_cast<int>(len * uniform(rng, 0.35, 0.65)), min_c, len - min_c);
    Part q = p;
    if (cut_x)
      p.r.x1 = p.r.x0 + at, q.r.x0 = p.r.x0 + at;
    else
      p.r.y1 = p.r.y0 + at, q.r.y0 = p.r.y0 + at;
    parts[static_cast<size_t>(best)] = p;
    parts.push_back(q);
  }

  // Rooms: one per part, except one merged pair that forms an L-shape.
  for (size_t k = 0; k < parts.size(); ++k) parts[k].room = static_cast<int>(k);
  if (merge_l) {
    std::vector<std::pair<size_t, size_t>> cand;
    for (size_t a = 0; a < parts.size(); ++a)
      for (size_t b = a + 1; b < parts.size(); ++b)
        if (!parts[a].corridor && !parts[b].corridor && rects_touch(parts[a].r, parts[b].r) &&
            !union_is_rect(parts[a].r, parts[b].r))
          cand.emplace_back(a, b);
    if (!cand.empty()) {
      const auto [a, b] = pick(rng, cand);
      parts[b].room = parts[a].room;
    }
  }
  // Compact room ids.
  std::map<int, int> ids;
  for (Part& p : parts) {
    auto it = ids.emplace(p.room, static_cast<int>(ids.size())).first;
    p.room = it->second;
  }
  // Random mirroring for variety (the L notch and corridor side move around).
  const bool flip_x = chance(rng, 0.5), flip_y = chance(rng, 0.5);
  L.nx = W;
  L.ny = H;
  L.labels.assign(static_cast<size_t>(W) * H, -1);
  L.rooms.resize(ids.size());
  std::vector<bool> is_corridor(ids.size(), false);
  for (Part& p : parts) {
    Rect r = p.r;
    if (flip_x) r = {W - r.x1, r.y0, W - r.x0, r.y1};
    if (flip_y) r = {r.x0, H - r.y1, r.x1, H - r.y0};
    Room& room = L.rooms[static_cast<size_t>(p.room)];
    room.id = p.room;
    room.rects.push_back(r);
    if (p.corridor) is_corridor[static_cast<size_t>(p.room)] = true;
    for (int j = r.y0; j < r.y1; ++j)
      for (int i = r.x0; i < r.x1; ++i) L.labels[static_cast<size_t>(j) * W + i] = p.room;
  }
  for (Room& room : L.rooms) {
    room.polygon = trace_polygon(L, room.id);
    room.area_m2 = polygon_area(room.polygon);
  }
  assign_types(L, rng, is_corridor);

  // Walls on every label boundary.
  const double t_ext = uniform(rng, 0.2, 0.25), t_int = uniform(rng, 0.1, 0.15);
  auto scan = [&](bool along_x) {
    const int lines = along_x ? H : W, cells_along = along_x ? W : H;
    for (int c = 0; c <= lines; ++c) {
      int run_start = 0, cur_a = -2, cur_b = -2;
      auto flush = [&](int end) {
        if (cur_a != cur_b && cur_a >= -1) {
          Wall w;
          w.along_x = along_x;
          w.coord = c * kCell;
          w.s0 = run_start * kCell;
          w.s1 = end * kCell;
          w.room_neg = cur_a;
          w.room_pos = cur_b;
          w.thickness_m = (cur_a < 0 || cur_b < 0) ? t_ext : t_int;
          L.walls.push_back(w);
        }
      };
      for (int s = 0; s <= cells_along; ++s) {
        int a = -2, b = -2;
        if (s < cells_along) {
          a = along_x ? L.label(s, c - 1) : L.label(c - 1, s);
          b = along_x ? L.label(s, c) : L.label(c, s);
        }
        if (a != cur_a || b != cur_b) {
          flush(s);
          run_start = s;
          cur_a = a;
          cur_b = b;
        }
      }
    }
  };
  scan(true);
  scan(false);

  // Doors: a random spanning tree over adjacent rooms (corridor links preferred) plus a few loops.
  struct Edge {
    int a, b;
    double weight;
  };
  std::map<std::pair<int, int>, size_t> longest;  // room pair -> index of its longest shared wall
  for (size_t k = 0; k < L.walls.size(); ++k) {
    const Wall& w = L.walls[k];
    if (w.room_neg < 0 || w.room_pos < 0) continue;
    const auto key = std::minmax(w.room_neg, w.room_pos);
    auto it = longest.find(key);
    if (it == longest.end() || w.s1 - w.s0 > L.walls[it->second].s1 - L.walls[it->second].s0) longest[key] = k;
  }
  std::vector<Edge> edges;
  for (const auto& [key, k] : longest) {
    const bool corr = L.rooms[key.first].type == RoomType::Corridor || L.rooms[key.second].type == RoomType::Corridor;
    edges.push_back({key.first, key.second, uniform01(rng) - (corr ? 1.0 : 0.0)});
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.weight < y.weight; });
  std::vector<int> parent(L.rooms.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  auto open_plan = [&](int a, int b) {
    auto social = [&](int r) {
      const RoomType t = L.rooms[r].type;
      return t == RoomType::Living || t == RoomType::Kitchen || t == RoomType::Dining;
    };
    return social(a) && social(b);
  };
  size_t components = L.rooms.size();
  for (const Edge& e : edges) {
    const bool joins = find(e.a) != find(e.b);
    if (!joins && !chance(rng, 0.2)) continue;
    Wall& w = L.walls[longest.at(std::minmax(e.a, e.b))];
    const double margin = 0.15 + std::max(t_ext, t_int) / 2;
    const double room_for = (w.s1 - w.s0) - 2 * margin;
    double width = P.office ? uniform(rng, 0.9, 1.2) : uniform(rng, 0.8, 0.95);
    if (open_plan(e.a, e.b) && chance(rng, 0.4)) width = std::max(width, std::min(room_for, uniform(rng, 1.5, 2.5)));
    if (room_for < 0.8) continue;
    width = std::min(width, room_for);
    const double c = w.s0 + margin + width / 2 + uniform01(rng) * (room_for - width);
    w.openings.emplace_back(c - width / 2, c + width / 2);
    Door d;
    d.center = w.along_x ? Eigen::Vector2d(c, w.coord) : Eigen::Vector2d(w.coord, c);
    d.width_m = width;
    d.wall_along_x = w.along_x;
    d.room_a = e.a;
    d.room_b = e.b;
    L.doors.push_back(d);
    if (joins) {
      parent[find(e.a)] = find(e.b);
      --components;
    }
  }
  return components == 1;
}

}  // namespace

Layout make_layout(const LayoutParams& params, Rng& rng) {
  require(params.target_area_m2 > 1.0, "layout: target area must exceed 1 m2");
  Layout L;
  for (int attempt = 0; attempt < 50; ++attempt)
    if (try_layout(params, rng, L)) return L;
  throw Error("layout: no connected floor plan found for " + std::to_string(params.rooms) + " rooms in " +
              std::to_string(params.target_area_m2) + " m2");
}

}  // namespace ans::scene
