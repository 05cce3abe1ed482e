#pragma once
// The one place that reads and writes whole files; errors name the path.
#include <filesystem>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace ans {

std::string read_text_file(const std::filesystem::path& path);
// The text a file holds; a name ending in .gz is gunzipped first (gzipped logs, datasets and JSON).
std::string read_text_or_gz_file(const std::filesystem::path& path);
void write_text_file(const std::filesystem::path& path, const std::string& text);  // creates parent folders
nlohmann::json read_json_file(const std::filesystem::path& path);  // .json or .json.gz
void write_json_file(const std::filesystem::path& path, const nlohmann::json& j, int indent = 1);  // .gz -> gzip

// Files installed with ans (QoS profiles, shipped models): `relative` (a file or folder) in the running binary's
// folder or up to three folders above it (a build tree: build/ans -> the source's models/), then in
// <binary>/../share/ans (an install). Empty when none exists; `looked` (optional) gets the paths tried.
std::filesystem::path find_beside_executable(const std::filesystem::path& relative, std::string* looked = nullptr);

std::string gunzip(const std::string& data, const std::string& what);  // `what` names the source in errors
std::string gzip(const std::string& data);

}  // namespace ans
