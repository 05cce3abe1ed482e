#pragma once
// Floor plans for generated scenes: rooms on a 5 cm cell grid (rectangles and L-shapes from a BSP of a rectangular
// or L-shaped footprint, optionally with a corridor), walls with thickness on room boundaries, and door openings
// chosen so every room is reachable. Coordinates: metres, the footprint spans [0, width] x [0, depth] at z = 0.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "common/rng.h"

namespace ans::scene {

enum class RoomType { Living, Bedroom, Kitchen, Bathroom, Dining, Office, Meeting, Corridor, Storage };
const char* to_string(RoomType type);

struct Room {
  int id = 0;
  RoomType type = RoomType::Living;
  std::vector<Eigen::Vector2d> polygon;  // counter-clockwise outline on the wall centre lines, metres
  double area_m2 = 0.0;                  // polygon area (wall centre lines)
  // The rectangles (cell units, [x0, x1) x [y0, y1)) whose union is the room.
  struct Rect { int x0, y0, x1, y1; };
  std::vector<Rect> rects;
};

struct Door {
  Eigen::Vector2d center;  // on the wall centre line, metres
  double width_m = 0.9;
  bool wall_along_x = true;  // the wall runs along x (the door is passed along y)
  int room_a = -1, room_b = -1;
};

// One straight wall run on a cell boundary between two labels (a room id or -1 outside).
struct Wall {
  bool along_x = true;
  double coord = 0.0;        // y of an along-x wall, x of an along-y wall
  double s0 = 0.0, s1 = 0.0; // extent along the wall
  double thickness_m = 0.1;
  int room_neg = -1, room_pos = -1;                  // label on the -coord / +coord side
  std::vector<std::pair<double, double>> openings;   // door intervals along the wall, sorted

  // The solid parts along the wall: [s0, s1] minus openings, extended by half the thickness at the run's ends so
  // corners close.
  std::vector<std::pair<double, double>> solid_pieces() const;
};

struct LayoutParams {
  double target_area_m2 = 25.0;  // floor area inside the walls
  int rooms = 3;
  bool office = false;
};

struct Layout {
  static constexpr double kCell = 0.05;  // metres
  int nx = 0, ny = 0;                    // grid size in cells
  std::vector<int> labels;               // nx * ny, room id or -1 outside, row-major (y rows)
  std::vector<Room> rooms;
  std::vector<Door> doors;
  std::vector<Wall> walls;
  bool office = false;

  int label(int i, int j) const { return (i < 0 || j < 0 || i >= nx || j >= ny) ? -1 : labels[j * nx + i]; }
  double width_m() const { return nx * kCell; }
  double depth_m() const { return ny * kCell; }
  // 1 for cells whose centre lies inside a wall's footprint.
  std::vector<uint8_t> wall_mask() const;
};

// Deterministic for the rng state. Throws ans::Error if no connected plan is found (should not happen for valid
// params; the generator retries with another stream).
Layout make_layout(const LayoutParams& params, Rng& rng);

}  // namespace ans::scene
