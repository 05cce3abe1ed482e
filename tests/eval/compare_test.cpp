// Comparing result folders (eval/compare.h): intervals, and `ans results` on real `ans explore` output.
#include "eval/compare.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/files.h"
#include "tests/eval/processes.h"

namespace ans::eval {
namespace {
namespace fs = std::filesystem;

TEST(Compare, IntervalIsTheMeanPlusMinusTwoStandardErrors) {
  const Interval i = mean_interval({0.0, 1.0});
  EXPECT_DOUBLE_EQ(i.mean, 0.5);
  EXPECT_NEAR(i.half_width, 1.96 * std::sqrt(0.5 / 2.0), 1e-12);
  EXPECT_EQ(mean_interval({0.3}).half_width, 0.0);
  EXPECT_EQ(mean_interval({}).n, 0);
}

TEST(Compare, ResultsOfExploreRunsMakeTheTableAndCurves) {
  test::TempDir tmp("ans-results");
  const fs::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  for (const char* policy : {"random", "fbe"}) {
    const std::string cmd = std::string(ANS_BIN) + " --log-level warn explore --scenes " + split.string() +
                            " --policy " + policy + " --episodes 2 --steps 60 --threads 1 --out " +
                            (tmp.path / policy).string() + " > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  const fs::path md = tmp.path / "results.md", html = tmp.path / "results.html";
  const std::string cmd = std::string(ANS_BIN) + " results --run Random=" + (tmp.path / "random").string() +
                          " --run FBE=" + (tmp.path / "fbe").string() + " --markdown " + md.string() + " --html " +
                          html.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;

  // The table's FBE %Cov is the mean of the episodes in explore's own summary.json.
  const nlohmann::json s = read_json_file(tmp.path / "fbe" / "summary.json");
  double sum = 0.0;
  for (const auto& e : s["episodes"]) sum += e["pct_cov"].get<double>();
  char mean[16];
  std::snprintf(mean, sizeof mean, "%.3f [", sum / s["episodes"].size());
  const std::string table = read_text_file(md);
  std::istringstream rows(table);
  std::string fbe_row;
  for (std::string l; std::getline(rows, l);)
    if (l.rfind("| FBE |", 0) == 0) fbe_row = l;
  ASSERT_FALSE(fbe_row.empty()) << table;
  EXPECT_NE(fbe_row.find("| 2 |"), std::string::npos) << fbe_row;
  EXPECT_NE(fbe_row.find(mean), std::string::npos) << "mean " << mean << " not in " << fbe_row;
  EXPECT_NE(table.find("%Cov small"), std::string::npos) << table;

  const RunResults r = read_results("FBE", tmp.path / "fbe");
  ASSERT_FALSE(r.curve_steps.empty());
  EXPECT_EQ(r.curve_steps.front(), 0);
  EXPECT_LE(r.curve_pct_cov.front(), r.curve_pct_cov.back());  // coverage never falls
  const std::string page = read_text_file(html);
  EXPECT_NE(page.find("<polyline"), std::string::npos);
  EXPECT_NE(page.find("Random"), std::string::npos);

  try {
    read_results("none", tmp.path / "missing");
    ADD_FAILURE() << "no error for a folder without results";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find((tmp.path / "missing").string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ans::eval
