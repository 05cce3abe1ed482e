#pragma once
// The habitat-layout dataset options (server/sim/habitat_dataset.h) that explore, server and eval share:
// --dataset SPLIT.json.gz --scene-dir DIR [--scenes-filter GLOB] [--strict]. Header-only.
#include <string>

#include <CLI/CLI.hpp>

#include "common/error.h"
#include "server/sim/habitat_dataset.h"

namespace ans::cli {

struct DatasetOptions {
  std::string dataset, scene_dir, scenes_filter;
  bool strict = false;

  bool given() const { return !dataset.empty(); }
  void add_to(CLI::App& cmd) {
    cmd.add_option("--dataset", dataset,
                   "a PointNav split file in habitat-lab's layout (data/datasets/pointnav/<name>/v1/<split>/"
                   "<split>.json.gz; MP3D / HM3D: its content/ folder); every episode runs from its start");
    cmd.add_option("--scene-dir", scene_dir,
                   "--dataset: the folder scene_id is relative to (habitat's data/scene_datasets)");
    cmd.add_option("--scenes-filter", scenes_filter, "--dataset: only scenes whose id matches this glob");
    cmd.add_flag("--strict", strict, "--dataset: a bad episode is an error (default: skipped, one line each)");
  }
  // `command` names the subcommand in errors.
  sim::DatasetConfig config(const std::string& command, std::uint64_t seed) const {
    require(dataset.empty() == scene_dir.empty(), command + ": --dataset and --scene-dir go together");
    sim::DatasetConfig c;
    c.episodes_file = dataset;
    c.scene_dir = scene_dir;
    c.scenes_filter = scenes_filter;
    c.strict = strict;
    c.seed = seed;
    return c;
  }
};

}  // namespace ans::cli
