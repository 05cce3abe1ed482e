#pragma once
// The one place that reads and writes whole files; errors name the path.
#include <filesystem>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace ans {

std::string read_text_file(const std::filesystem::path& path);
void write_text_file(const std::filesystem::path& path, const std::string& text);  // creates parent folders
nlohmann::json read_json_file(const std::filesystem::path& path);  // .json or .json.gz
void write_json_file(const std::filesystem::path& path, const nlohmann::json& j, int indent = 1);  // .gz -> gzip

std::string gunzip(const std::string& data, const std::string& what);  // `what` names the source in errors
std::string gzip(const std::string& data);

}  // namespace ans
