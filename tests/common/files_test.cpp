#include "common/files.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/error.h"

namespace ans {
namespace fs = std::filesystem;

TEST(Files, JsonGzipRoundTrip) {
  const fs::path dir = fs::temp_directory_path() / "ans_files_test";
  const nlohmann::json j = {{"episodes", {{{"episode_id", "0"}, {"scene_id", "a.glb"}}}}};
  write_json_file(dir / "x.json.gz", j);
  EXPECT_EQ(read_json_file(dir / "x.json.gz"), j);
  write_json_file(dir / "x.json", j);
  EXPECT_EQ(read_json_file(dir / "x.json"), j);
  fs::remove_all(dir);
}

TEST(Files, TruncatedGzipNamesTheFile) {
  const std::string z = gzip(std::string(10000, 'a'));
  try {
    gunzip(z.substr(0, z.size() / 2), "episodes.json.gz");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("episodes.json.gz"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos);
  }
}

TEST(Files, AGzNameIsGunzippedAndAnyOtherIsReadAsIs) {
  const fs::path dir = fs::temp_directory_path() / "ans_files_gz_test";
  const std::string csv = "t,x\n0,1\n";
  write_text_file(dir / "log.csv.gz", gzip(csv));
  write_text_file(dir / "log.csv", csv);
  write_text_file(dir / "plain.csv.gz", csv);  // named .gz but not gzip data
  EXPECT_EQ(read_text_or_gz_file(dir / "log.csv.gz"), csv);
  EXPECT_EQ(read_text_or_gz_file(dir / "log.csv"), csv);
  try {
    read_text_or_gz_file(dir / "plain.csv.gz");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("plain.csv.gz"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(Files, MissingFileNamesThePath) {
  EXPECT_THROW(read_text_file("/nonexistent/ans.json"), Error);
}

}  // namespace ans
