#include "server/scene/generator.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <set>
#include <string>

#include "common/error.h"

namespace ans::scene {
namespace {

GeneratorConfig small_config(SizeClass size = SizeClass::Small) {
  GeneratorConfig c;
  c.size = size;
  c.target_triangles = 20000;  // keep the tests fast
  return c;
}

TEST(GenerateScene, SameSeedSameMesh) {
  const auto a = generate_scene(small_config(), 42);
  const auto b = generate_scene(small_config(), 42);
  ASSERT_EQ(a.mesh.positions.size(), b.mesh.positions.size());
  EXPECT_EQ(a.mesh.indices, b.mesh.indices);
  EXPECT_EQ(a.mesh.triangle_material, b.mesh.triangle_material);
  for (size_t i = 0; i < a.mesh.positions.size(); ++i) ASSERT_EQ(a.mesh.positions[i], b.mesh.positions[i]);
  ASSERT_EQ(a.mesh.textures.size(), b.mesh.textures.size());
  for (size_t i = 0; i < a.mesh.textures.size(); ++i) EXPECT_EQ(a.mesh.textures[i].rgb, b.mesh.textures[i].rgb);
  EXPECT_EQ(a.floor_area_m2, b.floor_area_m2);
}

TEST(GenerateScene, DifferentSeedsDiffer) {
  const auto a = generate_scene(small_config(), 1);
  const auto b = generate_scene(small_config(), 2);
  EXPECT_TRUE(a.mesh.positions.size() != b.mesh.positions.size() || a.floor_area_m2 != b.floor_area_m2);
}

TEST(GenerateScene, FreeAreaWithinSizeClass) {
  for (SizeClass size : {SizeClass::Small, SizeClass::Large, SizeClass::XL}) {
    const AreaRange r = area_range(size);
    for (uint64_t seed = 0; seed < (size == SizeClass::XL ? 3u : 6u); ++seed) {
      const auto s = generate_scene(small_config(size), 100 + seed);
      EXPECT_GE(s.free_area_m2, r.lo_m2) << to_string(size) << " seed " << seed;
      EXPECT_LE(s.free_area_m2, r.hi_m2) << to_string(size) << " seed " << seed;
      EXPECT_LE(s.free_area_m2, s.floor_area_m2);
      EXPECT_GE(s.layout.rooms.size(), 1u);
      EXPECT_LE(s.layout.rooms.size(), 12u);
    }
  }
}

TEST(GenerateScene, RoomsConnectedByWideEnoughDoors) {
  for (uint64_t seed = 0; seed < 6; ++seed) {
    const auto s = generate_scene(small_config(SizeClass::Large), seed);
    const size_t n = s.layout.rooms.size();
    ASSERT_GE(n, 2u);
    EXPECT_GE(s.layout.doors.size(), n - 1);
    std::vector<int> comp(n);
    for (size_t i = 0; i < n; ++i) comp[i] = static_cast<int>(i);
    for (const Door& d : s.layout.doors) {
      EXPECT_GE(d.width_m, 0.8);
      const int a = comp[static_cast<size_t>(d.room_a)], b = comp[static_cast<size_t>(d.room_b)];
      for (int& c : comp) if (c == b) c = a;
    }
    for (int c : comp) EXPECT_EQ(c, comp[0]) << "seed " << seed;
    // Walls exist, are thick, and every door sits in an opening of a wall.
    ASSERT_FALSE(s.layout.walls.empty());
    for (const Wall& w : s.layout.walls) EXPECT_GE(w.thickness_m, 0.1);
    for (const Door& d : s.layout.doors) {
      bool found = false;
      for (const Wall& w : s.layout.walls)
        for (const auto& [o0, o1] : w.openings)
          found |= w.along_x == d.wall_along_x && std::abs(o1 - o0 - d.width_m) < 1e-9;
      EXPECT_TRUE(found);
    }
  }
}

TEST(GenerateScene, MaterialNamesSayWhatTheyAre) {
  const auto s = generate_scene(small_config(SizeClass::Large), 7);
  std::set<std::string> prefixes;
  for (const Material& m : s.mesh.materials) prefixes.insert(m.name.substr(0, m.name.find('_')));
  EXPECT_TRUE(prefixes.count("floor"));
  EXPECT_TRUE(prefixes.count("wall"));
  EXPECT_TRUE(prefixes.count("ceiling"));
  EXPECT_TRUE(prefixes.count("furniture"));
  EXPECT_FALSE(s.mesh.textures.empty());
  for (const Material& m : s.mesh.materials) EXPECT_LT(m.texture, static_cast<int>(s.mesh.textures.size()));
}

TEST(GenerateScene, FurnitureHeightsVaryAndTablesAreOpenBeneath) {
  bool low = false, blocking = false, tall = false, table = false;
  for (uint64_t seed = 0; seed < 4; ++seed) {
    const auto s = generate_scene(small_config(SizeClass::Large), seed);
    for (const FurnitureItem& f : s.furniture) {
      low |= f.hi.z() < 0.05;  // rugs
      blocking |= f.obstacle;
      tall |= f.hi.z() > 1.5;
      table |= f.kind == "table" || f.kind == "desk";
    }
    // Under a table top there is free space: only the legs reach the floor.
    for (const FurnitureItem& f : s.furniture) {
      if (f.kind != "table") continue;
      const Eigen::Vector3d c = (f.lo + f.hi) / 2;
      for (size_t t = 0; t < s.mesh.triangle_count(); ++t) {
        const Eigen::Vector3f& p = s.mesh.positions[s.mesh.indices[3 * t]];
        const bool under = std::abs(p.x() - c.x()) < 0.2 && std::abs(p.y() - c.y()) < 0.2 && p.z() > 0.05 &&
                           p.z() < f.hi.z() - 0.05;
        EXPECT_FALSE(under) << "geometry under a table at z " << p.z();
      }
    }
  }
  EXPECT_TRUE(low);
  EXPECT_TRUE(blocking);
  EXPECT_TRUE(tall);
  EXPECT_TRUE(table);
}

TEST(GenerateScene, TriangleBudgetAndDetail) {
  GeneratorConfig c = small_config();
  c.target_triangles = 50000;
  const auto s1 = generate_scene(c, 3);
  EXPECT_GT(s1.mesh.triangle_count(), 30000u);
  EXPECT_LE(s1.mesh.triangle_count(), 50000u);
  c.detail = 4.0;
  const auto s4 = generate_scene(c, 3);
  EXPECT_GT(s4.mesh.triangle_count(), 150000u);
  EXPECT_LE(s4.mesh.triangle_count(), 200000u);
  EXPECT_EQ(s4.floor_area_m2, s1.floor_area_m2);  // detail changes tessellation, not the scene
  EXPECT_EQ(s1.mesh.colors.size(), s1.mesh.positions.size());
  EXPECT_EQ(s1.mesh.uvs.size(), s1.mesh.positions.size());
}

// Mean triangle area of the triangles whose material name starts with prefix.
double mean_triangle_area(const Mesh& m, const std::string& prefix) {
  double area = 0.0;
  size_t n = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    if (m.materials[m.triangle_material[t]].name.rfind(prefix, 0) != 0) continue;
    const Eigen::Vector3f a = m.positions[m.indices[3 * t]], b = m.positions[m.indices[3 * t + 1]],
                          c = m.positions[m.indices[3 * t + 2]];
    area += 0.5 * static_cast<double>((b - a).cross(c - a).norm());
    ++n;
  }
  return n ? area / static_cast<double>(n) : 0.0;
}

TEST(GenerateScene, ShellIsTessellatedCoarserThanFurniture) {
  GeneratorConfig c = small_config();
  const auto adaptive = generate_scene(c, 5);
  const double floor = mean_triangle_area(adaptive.mesh, "floor_");
  const double furniture = mean_triangle_area(adaptive.mesh, "furniture_");
  ASSERT_GT(furniture, 0.0);
  // Cells of edge e x 8 vs e: up to 64x the area (less where a quad is narrower than a cell).
  EXPECT_GT(floor, 10.0 * furniture);
  c.shell_edge_scale = 1.0;
  const auto uniform_grid = generate_scene(c, 5);
  EXPECT_LT(mean_triangle_area(uniform_grid.mesh, "floor_"),
            3.0 * mean_triangle_area(uniform_grid.mesh, "furniture_"));
  // Tessellation only: the same layout, the same surfaces, the same budget.
  EXPECT_EQ(adaptive.floor_area_m2, uniform_grid.floor_area_m2);
  EXPECT_EQ(adaptive.mesh.bounds_max(), uniform_grid.mesh.bounds_max());
  EXPECT_LE(adaptive.mesh.triangle_count(), c.target_triangles);
  EXPECT_GT(adaptive.mesh.triangle_count(), c.target_triangles * 6 / 10);
}

TEST(GenerateScene, CeilingAndFloorBoundTheScene) {
  const auto s = generate_scene(small_config(), 11);
  EXPECT_NEAR(s.mesh.bounds_min().z(), 0.0f, 1e-5f);
  EXPECT_NEAR(s.mesh.bounds_max().z(), s.ceiling_m, 1e-4);
  EXPECT_GE(s.ceiling_m, 2.6);
  EXPECT_LE(s.ceiling_m, 3.0);
}

TEST(SplitSeeds, Disjoint) {
  std::set<uint64_t> seen;
  for (Split sp : {Split::Train, Split::Val, Split::Test})
    for (uint32_t i = 0; i < 200; ++i) EXPECT_TRUE(seen.insert(split_scene_seed(sp, 1, i)).second);
  EXPECT_EQ(split_scene_seed(Split::Val, 5, 3), split_scene_seed(Split::Val, 5, 3));
  EXPECT_EQ(split_scene_seed(Split::Test, 5, 3) >> 62, 2u);
}

TEST(GeneratorConfig, Validate) {
  GeneratorConfig c;
  c.detail = 0;
  EXPECT_THROW(c.validate(), Error);
  c = GeneratorConfig{};
  c.shell_edge_scale = 0.5;
  EXPECT_THROW(c.validate(), Error);
  EXPECT_THROW(parse_size_class("huge"), Error);
  EXPECT_EQ(parse_split("val"), Split::Val);
}

}  // namespace
}  // namespace ans::scene
