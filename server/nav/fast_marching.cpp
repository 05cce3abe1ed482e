#include "server/nav/fast_marching.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "common/error.h"

namespace ans::nav {

void FastMarching::start(const GridSpec& spec, std::span<const uint8_t> traversable) {
  require(traversable.size() == static_cast<size_t>(spec.size()),
          "fast marching: mask has " + std::to_string(traversable.size()) + " cells, grid has " +
              std::to_string(spec.size()));
  require(spec.size() < (int64_t{1} << 31), "fast marching: grid too large");
  const auto n = static_cast<size_t>(spec.size());
  if (dist_.size() != n) {
    dist_.assign(n, kInf);
    known_.assign(n, 0);
    heap_pos_.assign(n, -1);
    touched_.clear();
    touched_.reserve(n);
    heap_.reserve(n);
  } else {
    for (const int32_t c : touched_) {
      dist_[c] = kInf;
      known_[c] = 0;
    }
    for (const Entry& e : heap_) heap_pos_[e.cell] = -1;
    touched_.clear();
  }
  spec_ = spec;
  mask_ = traversable;
  heap_.clear();
  weight_ = 0.0f;
  marched_ = 0;
}

void FastMarching::add_source_cell(int ix, int iy, float distance_m) {
  if (!spec_.contains(ix, iy)) return;
  const auto c = static_cast<int32_t>(spec_.index(ix, iy));
  if (!mask_[c]) return;
  // Sources are boundary values: the march never lowers them (a second-order update near a point source would).
  known_[c] = 0;
  push_or_decrease(c, distance_m);
  known_[c] = kFixed;
}

bool FastMarching::straight_line_free(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  for (int k = 0; k <= 16; ++k) {
    const Eigen::Vector2d p = a + (b - a) * (k / 16.0);
    const Eigen::Vector2i c = spec_.cell_of(p.x(), p.y());
    if (!spec_.contains(c.x(), c.y()) || !mask_[spec_.index(c.x(), c.y())]) return false;
  }
  return true;
}

void FastMarching::add_source_point(const Eigen::Vector2d& xy) {
  // Exact distances in a small disk (where first-order marching is least accurate) to the cells in plain view.
  const Eigen::Vector2i c = spec_.cell_of(xy.x(), xy.y());
  const double r = kSourceRadiusCells * spec_.cell_m;
  const int k = static_cast<int>(std::ceil(kSourceRadiusCells));
  for (int dy = -k; dy <= k; ++dy) {
    for (int dx = -k; dx <= k; ++dx) {
      const int x = c.x() + dx, y = c.y() + dy;
      if (!spec_.contains(x, y)) continue;
      const Eigen::Vector2d p = spec_.center_of(x, y);
      const double d = (p - xy).norm();
      if ((std::abs(dx) <= 1 && std::abs(dy) <= 1) || (d <= r && straight_line_free(xy, p))) {
        add_source_cell(x, y, static_cast<float>(d));
      }
    }
  }
}

float FastMarching::key_of(int32_t cell, float value) const {
  if (weight_ == 0.0f) return value;
  const int w = spec_.width;
  const float dx = static_cast<float>(cell % w) - target_x_, dy = static_cast<float>(cell / w) - target_y_;
  return value + weight_ * static_cast<float>(spec_.cell_m) * std::sqrt(dx * dx + dy * dy);
}

void FastMarching::restart_above(float level) {
  for (const Entry& e : heap_) heap_pos_[e.cell] = -1;
  heap_.clear();
  std::size_t kept = 0;
  for (const int32_t c : touched_) {
    if (known_[c] == kFinal && dist_[c] < level && mask_[c]) {
      touched_[kept++] = c;
    } else {
      dist_[c] = kInf;
      known_[c] = 0;
    }
  }
  touched_.resize(kept);
  weight_ = 0.0f;  // the next run_toward() keys the heap for its target
  marched_ = 0;
  const int w = spec_.width, h = spec_.height;
  for (std::size_t k = 0; k < kept; ++k) {
    const int32_t c = touched_[k];
    const int ix = c % w, iy = c / w;
    const int32_t nb[4] = {ix > 0 ? c - 1 : -1, ix + 1 < w ? c + 1 : -1, iy > 0 ? c - w : -1, iy + 1 < h ? c + w : -1};
    const int nx[4] = {ix - 1, ix + 1, ix, ix}, ny[4] = {iy, iy, iy - 1, iy + 1};
    for (int j = 0; j < 4; ++j) {
      const int32_t n = nb[j];
      if (n < 0 || known_[n] || !mask_[n]) continue;
      push_or_decrease(n, solve(n, nx[j], ny[j]));
    }
  }
}

void FastMarching::push_or_decrease(int32_t cell, float value) {
  if (!(value < dist_[cell])) return;
  if (dist_[cell] == kInf && known_[cell] == 0) touched_.push_back(cell);
  dist_[cell] = value;
  const float key = key_of(cell, value);
  int32_t i = heap_pos_[cell];
  if (i < 0) {
    i = static_cast<int32_t>(heap_.size());
    heap_.push_back({key, cell});
  }
  // Sift up.
  while (i > 0) {
    const int32_t parent = (i - 1) >> 1;
    const Entry pe = heap_[parent];
    if (!(pe.key > key)) break;
    heap_[i] = pe;
    heap_pos_[pe.cell] = i;
    i = parent;
  }
  heap_[i] = {key, cell};
  heap_pos_[cell] = i;
}

int32_t FastMarching::pop() {
  const int32_t top = heap_[0].cell;
  heap_pos_[top] = -1;
  const Entry last = heap_.back();
  heap_.pop_back();
  const auto n = static_cast<int32_t>(heap_.size());
  if (n > 0) {
    int32_t i = 0;
    while (true) {
      int32_t child = 2 * i + 1;
      if (child >= n) break;
      if (child + 1 < n && heap_[child + 1].key < heap_[child].key) ++child;
      if (!(heap_[child].key < last.key)) break;
      heap_[i] = heap_[child];
      heap_pos_[heap_[i].cell] = i;
      i = child;
    }
    heap_[i] = last;
    heap_pos_[last.cell] = i;
  }
  return top;
}

// The upwind Eikonal update of a cell from its known neighbours.
float FastMarching::solve(int32_t cell, int ix, int iy) const {
  const int w = spec_.width, h = spec_.height;
  const double step = spec_.cell_m;
  // Per axis: (alpha, beta) of the term alpha (T - beta)^2; alpha = 0 when the axis has no known neighbour.
  double alpha[2] = {0, 0}, beta[2] = {0, 0}, first[2] = {0, 0};
  for (int axis = 0; axis < 2; ++axis) {
    const int pos = axis == 0 ? ix : iy, size = axis == 0 ? w : h;
    const int32_t stride = axis == 0 ? 1 : w;
    double best1 = kInf, best2 = kInf;
    for (int dir = -1; dir <= 1; dir += 2) {
      const int p1 = pos + dir;
      if (p1 < 0 || p1 >= size) continue;
      const int32_t n1 = cell + dir * stride;
      if (known_[n1] != kFinal || !(dist_[n1] < best1)) continue;
      best1 = dist_[n1];
      best2 = kInf;
      const int p2 = pos + 2 * dir;
      if (p2 >= 0 && p2 < size) {
        const int32_t n2 = cell + 2 * dir * stride;
        if (known_[n2] == kFinal && dist_[n2] <= dist_[n1]) best2 = dist_[n2];
      }
    }
    if (best1 == kInf) continue;
    first[axis] = best1;
    if (second_order && best2 < kInf) {
      alpha[axis] = 2.25;
      beta[axis] = (4.0 * best1 - best2) / 3.0;
    } else {
      alpha[axis] = 1.0;
      beta[axis] = best1;
    }
  }
  auto solve_terms = [&](const double* al, const double* be) -> double {
    double a = 0, b = 0, c = -step * step;
    for (int k = 0; k < 2; ++k) {
      a += al[k];
      b -= 2.0 * al[k] * be[k];
      c += al[k] * be[k] * be[k];
    }
    const double disc = b * b - 4.0 * a * c;
    return disc < 0 ? kInf : (-b + std::sqrt(disc)) / (2.0 * a);
  };
  if (alpha[0] > 0 && alpha[1] > 0) {
    // Both axes are upwind only if the result exceeds both neighbour values; else the smaller axis alone decides.
    const double upper = std::max(first[0], first[1]);
    double t = solve_terms(alpha, beta);
    if (t < kInf && t >= upper) return static_cast<float>(t);
    const double a1[2] = {1.0, 1.0};
    t = solve_terms(a1, first);
    if (t < kInf && t >= upper) return static_cast<float>(t);
  }
  int axis = alpha[0] > 0 ? 0 : 1;
  if (alpha[0] > 0 && alpha[1] > 0 && first[1] < first[0]) axis = 1;
  if (alpha[axis] == 0) return kInf;
  return static_cast<float>(beta[axis] + step / std::sqrt(alpha[axis]));
}

int32_t FastMarching::step() {
  const int w = spec_.width, h = spec_.height;
  const int32_t c = pop();
  known_[c] = kFinal;
  ++marched_;
  const int ix = c % w, iy = c / w;
  const int32_t nb[4] = {ix > 0 ? c - 1 : -1, ix + 1 < w ? c + 1 : -1, iy > 0 ? c - w : -1, iy + 1 < h ? c + w : -1};
  const int nx[4] = {ix - 1, ix + 1, ix, ix}, ny[4] = {iy, iy, iy - 1, iy + 1};
  for (int k = 0; k < 4; ++k) {
    const int32_t n = nb[k];
    if (n < 0 || !mask_[n]) continue;
    if (known_[n] == kFinal && weight_ > 0.0f) {
      // Guided order: n may have been fixed before c, one of its upwind neighbours; take it again if c lowers it
      // enough (label correcting), so the band stays close to the plain march's values.
      const float v = solve(n, nx[k], ny[k]);
      if (v < dist_[n] - kReopenTolerance * dist_[n]) {
        known_[n] = 0;
        push_or_decrease(n, v);
      }
      continue;
    }
    if (known_[n]) continue;
    push_or_decrease(n, solve(n, nx[k], ny[k]));
  }
  return c;
}

void FastMarching::run(int64_t stop_at) {
  require(weight_ == 0.0f, "fast marching: run() after run_toward() on the same march");
  while (!heap_.empty()) {
    if (step() == stop_at) return;
  }
}

void FastMarching::run_until(float max_distance_m) {
  require(weight_ == 0.0f, "fast marching: run_until() after run_toward() on the same march");
  while (!heap_.empty() && heap_[0].key <= max_distance_m) step();
}

bool FastMarching::run_toward(int64_t target, float margin_m, float weight, int64_t max_cells) {
  require(target >= 0 && target < spec_.size(), "fast marching: run_toward target outside the grid");
  require(weight >= 0.0f && weight <= 1.0f, "fast marching: run_toward weight must be in [0, 1]");
  const auto tx = static_cast<float>(target % spec_.width), ty = static_cast<float>(target / spec_.width);
  if (marched_ > 0) {
    require(weight == weight_ && tx == target_x_ && ty == target_y_,
            "fast marching: run_toward's weight or target changed in the middle of a march");
  } else {  // re-key the heap (sources, or a repair's seeds) for this weight and target
    weight_ = weight;
    target_x_ = tx;
    target_y_ = ty;
    for (Entry& e : heap_) e.key = key_of(e.cell, dist_[e.cell]);
    std::sort(heap_.begin(), heap_.end(), [](const Entry& x, const Entry& y) { return x.key < y.key; });
    for (size_t i = 0; i < heap_.size(); ++i) heap_pos_[heap_[i].cell] = static_cast<int32_t>(i);  // sorted = a heap
  }
  const int64_t stop = max_cells < 0 ? std::numeric_limits<int64_t>::max() : marched_ + max_cells;
  while (!heap_.empty() && !is_final(target)) {
    if (marched_ >= stop) return false;
    step();
  }
  if (!is_final(target)) return true;  // unreachable: every reachable cell is fixed
  const float bound = dist_[static_cast<size_t>(target)] + margin_m;
  while (!heap_.empty() && heap_[0].key <= bound) {
    if (marched_ >= stop) return false;
    step();
  }
  return true;
}

double FastMarching::at_point(const Eigen::Vector2d& xy) const {
  // Bilinear weights over the centres around xy.
  const double fx = (xy.x() - spec_.origin.x()) / spec_.cell_m - 0.5;
  const double fy = (xy.y() - spec_.origin.y()) / spec_.cell_m - 0.5;
  const int x0 = static_cast<int>(std::floor(fx)), y0 = static_cast<int>(std::floor(fy));
  const double tx = fx - x0, ty = fy - y0;
  const float d00 = at(x0, y0), d10 = at(x0 + 1, y0), d01 = at(x0, y0 + 1), d11 = at(x0 + 1, y0 + 1);
  if (d00 < kInf && d10 < kInf && d01 < kInf && d11 < kInf) {
    return (1 - ty) * ((1 - tx) * d00 + tx * d10) + ty * ((1 - tx) * d01 + tx * d11);
  }
  const Eigen::Vector2i c = spec_.cell_of(xy.x(), xy.y());
  double best = kInf;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const float d = at(c.x() + dx, c.y() + dy);
      if (d < kInf) best = std::min(best, d + (spec_.center_of(c.x() + dx, c.y() + dy) - xy).norm());
    }
  }
  return best;
}

double geodesic_distance(FastMarching& ws, const GridSpec& spec, std::span<const uint8_t> traversable,
                         const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  ws.start(spec, traversable);
  ws.add_source_point(a);
  ws.run();
  // A geodesic is never shorter than the straight line (second-order FMM undershoots diagonals by ~0.2%).
  return std::max(ws.at_point(b), (b - a).norm());
}

}  // namespace ans::nav
