// `ans explore --dataset --scene-dir` on habitat-lab's two layouts (issue 14), built from a generated split: Gibson
// style (every episode in the split file, scene_id "data/scene_datasets/gibson/<scene>.glb") and MP3D style (an
// empty split file, content/<scene>.json.gz, scene_id "mp3d/<scene>/<scene>.glb"). Every episode runs from its
// start; an episode whose scene file is missing and one that starts off the navigable area are named and skipped.
// `ans server --dataset` + `ans eval --dataset` over DDS: domain 186. `ans scenes episodes` writes such datasets.
#include <gtest/gtest.h>
#include <signal.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "common/files.h"
#include "server/scene/episodes.h"
#include "server/scene/frames.h"
#include "tests/server/sim/test_scenes.h"
#include "tests/eval/processes.h"
#include "tests/server/service/server_watch.h"

namespace ans {
namespace {
namespace fs = std::filesystem;

struct Layout {
  fs::path split_file, scene_dir;
};

// The generated split's episodes, rewritten into habitat's layout under root. Returns the episodes file and the
// scenes dir; `bad` adds one episode of a missing scene and one that starts in a wall-less void far outside.
Layout make_layout(const fs::path& split, const fs::path& root, bool mp3d) {
  scene::EpisodeDataset d = scene::read_episodes(split / "episodes.json.gz");
  const fs::path scenes = root / "data" / "scene_datasets";
  std::map<std::string, std::vector<scene::PointNavEpisode>> by_scene;
  for (scene::PointNavEpisode e : d.episodes) {
    const std::string name = fs::path(e.scene_id).stem().string();
    const fs::path rel = mp3d ? fs::path("mp3d") / name / (name + ".glb") : fs::path("gibson") / (name + ".glb");
    fs::create_directories((scenes / rel).parent_path());
    if (!fs::exists(scenes / rel)) fs::copy_file(split / e.scene_id, scenes / rel);
    e.scene_id = mp3d ? rel.string() : "data/scene_datasets/" + rel.string();
    by_scene[name].push_back(e);
  }
  // The bad ones: a scene nobody has, and a start 500 m away.
  scene::PointNavEpisode missing = d.episodes.front(), off = d.episodes.front();
  missing.episode_id = "missing";
  missing.scene_id = mp3d ? "mp3d/Nowhere/Nowhere.glb" : "data/scene_datasets/gibson/Nowhere.glb";
  off.episode_id = "off";
  off.start_position = Eigen::Vector3d(500.0, 0.0, 500.0);
  const std::string first = by_scene.begin()->first;
  off.scene_id = by_scene.begin()->second.front().scene_id;
  const fs::path dir = root / "data" / "datasets" / "pointnav" / (mp3d ? "mp3d" : "gibson") / "v1" / "val";
  fs::create_directories(dir);
  if (!mp3d) {
    scene::EpisodeDataset all;
    for (auto& [name, eps] : by_scene)
      for (auto& e : eps) all.episodes.push_back(e);
    all.episodes.push_back(missing);
    all.episodes.push_back(off);
    scene::write_episodes(dir / "val.json.gz", all);
  } else {
    scene::write_episodes(dir / "val.json.gz", scene::EpisodeDataset{});  // empty: the episodes are in content/
    fs::create_directories(dir / "content");
    for (auto& [name, eps] : by_scene) {
      scene::EpisodeDataset part;
      part.episodes = eps;
      if (name == first) part.episodes.push_back(off);
      scene::write_episodes(dir / "content" / (name + ".json.gz"), part);
    }
    scene::EpisodeDataset nowhere;
    nowhere.episodes.push_back(missing);
    scene::write_episodes(dir / "content" / "Nowhere.json.gz", nowhere);
  }
  return {dir / "val.json.gz", scenes};
}

TEST(HabitatLayout, ExploreRunsEveryEpisodeOfBothLayoutsFromItsStart) {
  test::TempDir tmp("ans-habitat-layout");
  const fs::path split = test::make_split(ANS_BIN, tmp.path, 2);  // 2 scenes x 3 episodes
  ASSERT_FALSE(split.empty());
  for (const bool mp3d : {false, true}) {
    const fs::path root = tmp.path / (mp3d ? "mp3d" : "gibson");
    const Layout layout = make_layout(split, root, mp3d);
    const fs::path out = root / "out";
    const std::string cmd = std::string(ANS_BIN) + " --log-level warn explore --dataset " + layout.split_file.string() +
                            " --scene-dir " + layout.scene_dir.string() + " --steps 30 --threads 1 --map-size 240 --out " +
                            out.string() + " > " + (root / "log.txt").string() + " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << read_text_file(root / "log.txt");
    const nlohmann::json summary = read_json_file(out / "summary.json");
    EXPECT_EQ(summary["overall"]["episodes"].get<int>(), 6) << (mp3d ? "mp3d" : "gibson");
    EXPECT_EQ(summary["dataset"]["skipped"].get<int>(), 2);
    const std::string log = read_text_file(root / "log.txt");
    EXPECT_NE(log.find("episode missing of"), std::string::npos) << log;
    EXPECT_NE(log.find("not found"), std::string::npos) << log;
    EXPECT_NE(log.find("episode off of"), std::string::npos) << log;
    EXPECT_NE(log.find("off the navigable area"), std::string::npos) << log;
    // Each episode started where the dataset says: the same episodes through the generated split folder (its
    // episodes.json.gz, same order, so the same seeds) cover exactly the same area.
    ASSERT_EQ(summary["episodes"].size(), 6u);
    const fs::path ref = root / "ref";
    const std::string ref_cmd = std::string(ANS_BIN) + " --log-level warn explore --scenes " + split.string() +
                                " --episodes 3 --steps 30 --threads 1 --map-size 240 --out " + ref.string() +
                                " > /dev/null 2>&1";
    ASSERT_EQ(std::system(ref_cmd.c_str()), 0);
    const nlohmann::json expected = read_json_file(ref / "summary.json");
    // Ids differ (the split names them <scene>:k, the dataset by its episode_id); the order is the same.
    ASSERT_EQ(expected["episodes"].size(), 6u);
    for (std::size_t i = 0; i < 6; ++i) {
      const auto& got = summary["episodes"][i];
      const auto& want = expected["episodes"][i];
      EXPECT_EQ(got["scene_id"], want["scene_id"]) << i;
      EXPECT_DOUBLE_EQ(got["cov_m2"].get<double>(), want["cov_m2"].get<double>())
          << got["episode_id"] << " vs " << want["episode_id"];
    }
  }
}

// --scenes-filter and --episodes select; --strict refuses the bad episodes.
TEST(HabitatLayout, FilterEpisodesAndStrict) {
  test::TempDir tmp("ans-habitat-filter");
  const fs::path split = test::make_split(ANS_BIN, tmp.path, 2);
  ASSERT_FALSE(split.empty());
  const Layout layout = make_layout(split, tmp.path / "mp3d", true);
  const std::string base = std::string(ANS_BIN) + " --log-level warn explore --dataset " + layout.split_file.string() +
                           " --scene-dir " + layout.scene_dir.string() + " --steps 10 --threads 1 --map-size 240 ";
  const fs::path out = tmp.path / "out";
  ASSERT_EQ(std::system((base + "--scenes-filter '*0001' --episodes 2 --out " + out.string() + " > /dev/null 2>&1").c_str()), 0);
  const nlohmann::json summary = read_json_file(out / "summary.json");
  EXPECT_EQ(summary["overall"]["episodes"].get<int>(), 2);
  for (const auto& e : summary["episodes"]) EXPECT_NE(e.dump().find("0001"), std::string::npos) << e.dump();
  EXPECT_NE(std::system((base + "--strict --out " + (tmp.path / "strict").string() + " > /dev/null 2>&1").c_str()), 0);
}

// A server started on the dataset and an eval client naming the same dataset: every episode that can run is
// evaluated from its start, the bad ones are named by both and skipped, and the result is exactly what the same
// episodes give through the generated split folder (the same scene order and per-scene episode index k, hence the
// same seeds).
TEST(HabitatLayout, ServerAndEvalRunTheDatasetLikeTheSplit) {
  test::TempDir tmp("ans-habitat-dds");
  const fs::path split = test::make_split(ANS_BIN, tmp.path, 2);  // 2 scenes x 3 episodes
  ASSERT_FALSE(split.empty());
  for (const bool mp3d : {false, true}) {
    const Layout layout = make_layout(split, tmp.path / (mp3d ? "mp3d" : "gibson"), mp3d);
    const std::vector<std::string> data = {"--dataset", layout.split_file.string(), "--scene-dir",
                                           layout.scene_dir.string()};
    dds::DdsConfig c;
    c.domain_id = 186;
    service::WorkerClient observer(c);
    auto run = [&](const std::vector<std::string>& source, const std::string& episodes, const std::string& name,
                   const fs::path& report,
                   std::string* eval_log) {
      std::vector<std::string> server = {ANS_BIN, "--log-level", "warn", "server", "--envs", "2", "--name", name,
                                         "--domain", "186", "--seed", "3", "--threads", "1"};
      server.insert(server.end(), source.begin(), source.end());
      test::ChildProcess s(server);
      const std::string ready = test::line_starting(s, "server ");
      ASSERT_NE(ready.find(" ready: 2 envs over 2 scenes"), std::string::npos) << ready;
      ASSERT_TRUE(test::server_reaches(observer, name, [](const auto&) { return true; }, std::chrono::seconds(10)));
      std::vector<std::string> eval = {ANS_BIN, "--log-level", "warn", "eval", "--episodes", episodes, "--steps", "30",
                                       "--envs", "2", "--policy", "fbe", "--map-size", "240", "--seed", "3",
                                       "--report", report.string(), "--domain", "186", "--threads", "1",
                                       "--server", name};
      eval.insert(eval.end(), source.begin(), source.end());
      const std::string log_file = (report.string() + ".log");
      std::string cmd;
      for (const std::string& x : eval) cmd += "'" + x + "' ";
      ASSERT_EQ(std::system((cmd + "> " + log_file + " 2>&1").c_str()), 0) << read_text_file(log_file);
      if (eval_log != nullptr) *eval_log = read_text_file(log_file);
      EXPECT_EQ(s.stop(SIGTERM), 0);
    };
    const fs::path got_dir = tmp.path / (mp3d ? "mp3d-eval" : "gibson-eval");
    const fs::path want_dir = tmp.path / (mp3d ? "mp3d-ref" : "gibson-ref");
    std::string log;
    run(data, "0", "hd", got_dir, &log);  // all
    if (::testing::Test::HasFatalFailure()) return;
    EXPECT_NE(log.find("episode missing of"), std::string::npos) << log;
    EXPECT_NE(log.find("off the navigable area"), std::string::npos) << log;
    EXPECT_NE(log.find("eval: 6 episodes of " + layout.split_file.string() + ", 2 skipped"), std::string::npos)
        << log;
    run({"--scenes", split.string()}, "6", "hs", want_dir, nullptr);
    if (::testing::Test::HasFatalFailure()) return;
    const nlohmann::json got = read_json_file(got_dir / "metrics.json");
    const nlohmann::json want = read_json_file(want_dir / "metrics.json");
    EXPECT_EQ(got["run"]["scenes"], layout.split_file.string());
    ASSERT_EQ(got["episodes"].size(), 6u);
    ASSERT_EQ(want["episodes"].size(), 6u);
    // The split's run takes the k-th episode of every scene in turn, the dataset's run the file's order: match on
    // the scene and the file's episode, whose id the dataset run reports ("<scene>:<episode_id>").
    const scene::EpisodeDataset file = scene::read_episodes(split / "episodes.json.gz");
    for (const auto& g : got["episodes"]) {
      const std::string id = g["episode_id"];
      const std::string scene_id = fs::path(g["scene_id"].get<std::string>()).stem().string();  // the file
      const std::string episode_id = id.substr(id.rfind(':') + 1);
      int k = -1, seen = 0;
      for (const scene::PointNavEpisode& e : file.episodes) {
        if (fs::path(e.scene_id).stem().string() != scene_id) continue;
        if (e.episode_id == episode_id) k = seen;
        ++seen;
      }
      ASSERT_GE(k, 0) << id << " " << g.dump();
      const std::string want_id = scene_id + ":" + std::to_string(k);
      const auto w = std::find_if(want["episodes"].begin(), want["episodes"].end(),
                                  [&](const nlohmann::json& x) { return x["episode_id"] == want_id; });
      ASSERT_NE(w, want["episodes"].end()) << want_id;
      EXPECT_DOUBLE_EQ(g["cov_m2"].get<double>(), (*w)["cov_m2"].get<double>()) << id << " vs " << want_id;
      EXPECT_EQ(g["steps"], (*w)["steps"]) << id;
    }
    EXPECT_TRUE(fs::exists(got_dir / "index.html"));
  }
}

// `ans scenes episodes` makes a habitat-layout dataset for any mesh folder (here a generated scene, renamed as a
// user's own file would be): episodes on navigable starts with their geodesic distances, scene_id relative to the
// scene dir, in both layouts, and `explore --dataset` runs every one of them from its start.
TEST(HabitatLayout, ScenesEpisodesMakesADatasetOfAnyMeshFolder) {
  test::TempDir tmp("ans-habitat-episodes");
  const fs::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  const fs::path scenes = tmp.path / "data" / "scene_datasets";
  fs::create_directories(scenes / "mine" / "flat");
  fs::copy_file(split / "gen_val_s5_0000.glb", scenes / "mine" / "flat" / "home.glb");
  for (const bool content : {false, true}) {
    const fs::path file = tmp.path / "data" / "datasets" / "pointnav" / (content ? "c" : "g") / "v1" / "val" / "val.json.gz";
    const std::string cmd = std::string(ANS_BIN) + " --log-level warn scenes episodes --scenes " +
                            (scenes / "mine").string() + " --scene-dir " + scenes.string() + " --count 4 --seed 2 " +
                            (content ? "--content " : "") + "--out " + file.string() + " > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    const scene::EpisodeDataset top = scene::read_episodes(file);
    const scene::EpisodeDataset d =
        content ? scene::read_episodes(file.parent_path() / "content" / "home.json.gz") : top;
    EXPECT_EQ(top.episodes.empty(), content);
    ASSERT_EQ(d.episodes.size(), 4u);
    for (const scene::PointNavEpisode& e : d.episodes) {
      EXPECT_EQ(e.scene_id, "mine/flat/home.glb");
      ASSERT_EQ(e.goals.size(), 1u);
      ASSERT_TRUE(e.geodesic_distance.has_value());
      EXPECT_GE(*e.geodesic_distance, 1.0);
      EXPECT_GE(*e.geodesic_distance, (e.goals[0].position - e.start_position).norm() - 1e-6);
    }
    const fs::path out = tmp.path / (content ? "c-out" : "g-out");
    const std::string run = std::string(ANS_BIN) + " --log-level warn explore --dataset " + file.string() +
                            " --scene-dir " + scenes.string() + " --steps 10 --threads 1 --map-size 240 --out " +
                            out.string() + " > /dev/null 2>&1";
    ASSERT_EQ(std::system(run.c_str()), 0);
    const nlohmann::json summary = read_json_file(out / "summary.json");
    EXPECT_EQ(summary["overall"]["episodes"].get<int>(), 4);
    EXPECT_EQ(summary["dataset"]["skipped"].get<int>(), 0);
  }
  // A file outside --scene-dir cannot be named relative to it.
  const std::string outside = std::string(ANS_BIN) + " --log-level warn scenes episodes --scenes " +
                              (split / "gen_val_s5_0000.glb").string() + " --scene-dir " + scenes.string() +
                              " --out " + (tmp.path / "x.json.gz").string() + " > /dev/null 2>&1";
  EXPECT_NE(std::system(outside.c_str()), 0);
}

// `ans scenes check` names each episode that cannot run as its file says: the layout's missing scene and off-area
// start, a goal moved out of every region, and a geodesic distance the file gets wrong by half; the rest pass.
TEST(HabitatLayout, ScenesCheckNamesWhatCannotRun) {
  test::TempDir tmp("ans-habitat-check");
  const fs::path split = test::make_split(ANS_BIN, tmp.path, 2);
  ASSERT_FALSE(split.empty());
  const Layout layout = make_layout(split, tmp.path / "gibson", false);
  scene::EpisodeDataset d = scene::read_episodes(layout.split_file);
  d.episodes[1].goals[0].position = Eigen::Vector3d(500.0, d.episodes[1].goals[0].position.y(), 500.0);
  d.episodes[2].geodesic_distance = *d.episodes[2].geodesic_distance * 1.5;
  d.episodes[2].info["geodesic_distance"] = *d.episodes[2].geodesic_distance;
  scene::write_episodes(layout.split_file, d);
  const fs::path log = tmp.path / "check.txt";
  const std::string cmd = std::string(ANS_BIN) + " --log-level error scenes check --dataset " +
                          layout.split_file.string() + " --scene-dir " + layout.scene_dir.string() + " > " +
                          log.string() + " 2>&1";
  EXPECT_NE(std::system(cmd.c_str()), 0);  // problems: exit status 1
  const std::string out = read_text_file(log);
  auto problem = [&](const std::string& episode, const std::string& what) {
    for (std::size_t at = out.find("problem: episode " + episode + " of "); at != std::string::npos;
         at = out.find("problem: episode " + episode + " of ", at + 1)) {
      if (out.substr(at, out.find('\n', at) - at).find(what) != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(problem("missing", "not found")) << out;
  EXPECT_TRUE(problem("off", "off the navigable area")) << out;
  EXPECT_TRUE(problem(d.episodes[1].episode_id, "cannot be reached")) << out;
  EXPECT_TRUE(problem(d.episodes[2].episode_id, "in the file")) << out;
  EXPECT_NE(out.find("checked 8 episodes"), std::string::npos) << out;
  EXPECT_NE(out.find("6 can start, 4 problems"), std::string::npos) << out;
}

// `ans bench sim|render --dataset` benchmark the dataset's scenes (each once, the missing one left out).
TEST(HabitatLayout, BenchTakesTheDataset) {
  test::TempDir tmp("ans-habitat-bench");
  const fs::path split = test::make_split(ANS_BIN, tmp.path, 2);
  ASSERT_FALSE(split.empty());
  const Layout layout = make_layout(split, tmp.path / "mp3d", true);
  const std::string data = " --dataset " + layout.split_file.string() + " --scene-dir " + layout.scene_dir.string();
  for (const std::string bench : {"sim --envs 2 --steps 5 --rounds 1 --resets 2", "render --agents 2 --frames 2"}) {
    const fs::path out = tmp.path / "bench.json";
    const std::string cmd = std::string(ANS_BIN) + " --log-level error bench " + bench + " --threads 1" + data + " > " +
                            out.string();
    ASSERT_EQ(std::system(cmd.c_str()), 0) << bench;
    const nlohmann::json j = nlohmann::json::parse(read_text_file(out));
    const std::size_t scenes = j["scenes"].is_array() ? j["scenes"].size() : j["scenes"].get<std::size_t>();
    EXPECT_EQ(scenes, 2u) << bench << ": " << j.dump();
  }
}

// A room as a user's own files would have it: OBJ + MTL with a PNG texture on the floor, or PLY with vertex colours
// (y up, as habitat's files). Written by hand here, not by ans's exporter.
void write_obj_room(const fs::path& dir, float w, float d) {
  const scene::Mesh m = sim::testing::box_room(w, d);
  std::ofstream obj(dir / "room.obj"), mtl(dir / "room.mtl");
  obj << "mtllib room.mtl\n";
  for (const Eigen::Vector3f& p : m.positions) {
    const Eigen::Vector3f q = scene::world_to_y_up(p);
    obj << "v " << q.x() << " " << q.y() << " " << q.z() << "\n";
    obj << "vt " << p.x() << " " << p.y() << "\n";  // metric UVs: the texture repeats each metre
  }
  for (std::size_t i = 0; i < m.materials.size(); ++i) {
    mtl << "newmtl " << m.materials[i].name << "\nKd 0.7 0.6 0.5\n" << (i == 0 ? "map_Kd floor.png\n" : "");
    obj << "usemtl " << m.materials[i].name << "\n";
    for (std::size_t t = 0; t < m.triangle_count(); ++t) {
      if (m.triangle_material[t] != i) continue;
      obj << "f";
      for (int k = 0; k < 3; ++k) obj << " " << m.indices[3 * t + k] + 1 << "/" << m.indices[3 * t + k] + 1;
      obj << "\n";
    }
  }
  cv::Mat img(8, 8, CV_8UC3, cv::Scalar(40, 90, 160));
  img(cv::Rect(0, 0, 4, 4)) = cv::Scalar(200, 200, 200);
  cv::imwrite((dir / "floor.png").string(), img);
}

void write_ply_room(const fs::path& file, float w, float d) {
  const scene::Mesh m = sim::testing::box_room(w, d);
  std::ofstream ply(file);
  ply << "ply\nformat ascii 1.0\nelement vertex " << m.positions.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
         "property uchar blue\nelement face "
      << m.triangle_count() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Eigen::Vector3f& p : m.positions) {
    const Eigen::Vector3f q = scene::world_to_y_up(p);
    ply << q.x() << " " << q.y() << " " << q.z() << " " << (p.z() < 0.01f ? "180 120 60" : "230 230 220") << "\n";
  }
  for (std::size_t t = 0; t < m.triangle_count(); ++t)
    ply << "3 " << m.indices[3 * t] << " " << m.indices[3 * t + 1] << " " << m.indices[3 * t + 2] << "\n";
}

// A folder of a user's own files in three formats (OBJ + MTL + PNG, PLY with vertex colours, a textured .glb with
// embedded images): `ans scenes episodes` makes a dataset of it and `ans explore --dataset` runs every episode (the
// server and eval client load datasets the same way: ServerAndEvalRunTheDatasetLikeTheSplit); the OBJ's texture
// and the PLY's colours are read.
TEST(HabitatLayout, ObjPlyAndTexturedGlbScenesRunAsADataset) {
  test::TempDir tmp("ans-habitat-formats");
  const fs::path scenes = tmp.path / "data" / "scene_datasets";
  fs::create_directories(scenes / "mine" / "obj");
  write_obj_room(scenes / "mine" / "obj", 5.0f, 4.0f);
  write_ply_room(scenes / "mine" / "scan.ply", 4.0f, 4.0f);
  const std::string gen = std::string(ANS_BIN) + " --log-level warn scenes generate --split val --count 1 --size small"
                          " --triangles 5000 --episodes 0 --seed 8 --out " + (tmp.path / "gen").string() + " > /dev/null";
  ASSERT_EQ(std::system(gen.c_str()), 0);  // with textures (embedded PNGs)
  fs::copy_file(tmp.path / "gen" / "val" / "gen_val_s8_0000.glb", scenes / "mine" / "textured.glb");
  const fs::path file = tmp.path / "data" / "datasets" / "pointnav" / "mine" / "v1" / "val" / "val.json.gz";
  const std::string episodes = std::string(ANS_BIN) + " --log-level warn scenes episodes --scenes " +
                               (scenes / "mine").string() + " --scene-dir " + scenes.string() +
                               " --count 2 --difficulty easy --seed 3 --out " + file.string() + " > " +
                               (tmp.path / "episodes.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(episodes.c_str()), 0) << read_text_file(tmp.path / "episodes.txt");
  const scene::EpisodeDataset d = scene::read_episodes(file);
  std::set<std::string> ids;
  for (const auto& e : d.episodes) ids.insert(e.scene_id);
  EXPECT_EQ(ids, (std::set<std::string>{"mine/obj/room.obj", "mine/scan.ply", "mine/textured.glb"}));
  const fs::path out = tmp.path / "explore";
  const std::string run = std::string(ANS_BIN) + " --log-level warn explore --dataset " + file.string() +
                          " --scene-dir " + scenes.string() + " --steps 20 --threads 1 --map-size 240 --out " +
                          out.string() + " > " + (tmp.path / "explore.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(run.c_str()), 0) << read_text_file(tmp.path / "explore.txt");
  const nlohmann::json summary = read_json_file(out / "summary.json");
  EXPECT_EQ(summary["overall"]["episodes"].get<int>(), static_cast<int>(d.episodes.size()));
  EXPECT_EQ(summary["dataset"]["skipped"].get<int>(), 0);
  for (const auto& e : summary["episodes"]) EXPECT_GT(e["cov_m2"].get<double>(), 0.5) << e.dump();
  // The OBJ's texture and the PLY's colours arrive: `ans scenes info` sees them.
  const fs::path info = tmp.path / "info.txt";
  ASSERT_EQ(std::system((std::string(ANS_BIN) + " scenes info " + (scenes / "mine" / "obj" / "room.obj").string() +
                         " > " + info.string() + " && " + ANS_BIN + " scenes info " +
                         (scenes / "mine" / "scan.ply").string() + " >> " + info.string())
                            .c_str()),
            0);
  const std::string text = read_text_file(info);
  EXPECT_NE(text.find("floor.png 8x8"), std::string::npos) << text;
  EXPECT_NE(text.find("vertex colours: yes"), std::string::npos) << text;
}

}  // namespace
}  // namespace ans
