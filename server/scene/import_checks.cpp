#include "server/scene/import_checks.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "common/error.h"

namespace ans::scene {

namespace fs = std::filesystem;

namespace {

// Inputs that make assimp 5.2 loop forever instead of failing are refused before it sees them (found by
// tests/fuzz/mesh_loader_fuzz; docs/RELIABILITY.md "Fuzzing"): its PLY reader spins on a header that never ends or
// has a line it does not know (an unknown property type), so a PLY header must follow the PLY grammar.
void check_ply_header(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string what = "cannot load mesh " + path.string() + ": ";
  static const std::set<std::string> kTypes = {"char",  "uchar",  "short", "ushort", "int",    "uint",
                                               "float", "double", "int8",  "uint8",  "int16",  "uint16",
                                               "int32", "uint32", "float32", "float64"};
  std::string line;
  std::size_t bytes = 0;
  for (int n = 1; std::getline(in, line); ++n) {
    bytes += line.size() + 1;
    require(bytes <= 64 * 1024, what + "its PLY header has no end_header in the first 64 KiB");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    require(std::all_of(line.begin(), line.end(), [](unsigned char c) { return c == '\t' || (c >= 0x20 && c < 0x7f); }),
            what + "PLY header line " + std::to_string(n) + " has a control or non-ASCII character");
    std::istringstream words(line);
    std::vector<std::string> w{std::istream_iterator<std::string>(words), std::istream_iterator<std::string>()};
    const std::string at = what + "PLY header line " + std::to_string(n) + ": ";
    if (n == 1) {
      require(line == "ply", what + "not a PLY file (its first line is not 'ply')");  // assimp: any case
      continue;
    }
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      require(w.size() == 1, what + "PLY header line " + std::to_string(n) + ": 'end_header' must stand alone");
      return;
    }
    if (w[0] == "format") {
      require(w.size() == 3 && (w[1] == "ascii" || w[1] == "binary_little_endian" || w[1] == "binary_big_endian"),
              at + "expected 'format ascii|binary_little_endian|binary_big_endian VERSION'");
    } else if (w[0] == "element") {
      require(w.size() == 3 && !w[2].empty() && std::all_of(w[2].begin(), w[2].end(), ::isdigit),
              at + "expected 'element NAME COUNT'");
    } else if (w[0] == "property") {
      const bool list = w.size() == 5 && w[1] == "list" && kTypes.count(w[2]) && kTypes.count(w[3]);
      require(list || (w.size() == 3 && kTypes.count(w[1])), at + "unknown property '" + line.substr(0, 80) + "'");
    } else {
      require(false, at + "unknown keyword '" + w[0].substr(0, 40) + "'");
    }
  }
  require(false, what + "its PLY header has no end_header");
}

// assimp 5.2 reads IFC2X3 only: an IFC4 file fails on its first entity whose fields changed (a message about
// "argument 9 to IfcSpace") or worse, so the schema is named instead. The header is in the first few KiB.
void check_ifc_schema(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(16 * 1024, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  std::transform(head.begin(), head.end(), head.begin(), [](unsigned char c) { return std::toupper(c); });
  const auto at = head.find("FILE_SCHEMA");
  if (at == std::string::npos) return;  // assimp will say what is wrong
  const auto open = head.find('\'', at), close = open == std::string::npos ? open : head.find('\'', open + 1);
  if (close == std::string::npos) return;
  const std::string schema = head.substr(open + 1, close - open - 1);
  require(schema.rfind("IFC2X3", 0) == 0, "cannot load mesh " + path.string() + ": it is " + schema +
                                               " and assimp reads IFC2X3 only; export it as IFC2X3, glTF or OBJ");
}

// assimp picks its PLY reader by the extension, or, when the extension's importer declines the file (a .glb
// without the glTF magic), by content with "ply" near the start, case-insensitively. So: a .glb must be binary
// glTF, and a .ply, or a file that starts like one, must have a well-formed PLY header.
}  // namespace

void check_before_import(const fs::path& path) {
  auto lower = [](std::string x) {
    std::transform(x.begin(), x.end(), x.begin(), [](unsigned char c) { return std::tolower(c); });
    return x;
  };
  const std::string ext = lower(path.extension().string());
  char magic[4] = {};
  std::ifstream in(path, std::ios::binary);
  in.read(magic, 4);
  const std::string head(magic, static_cast<std::size_t>(in.gcount()));
  if (ext == ".glb")
    require(head == "glTF", "cannot load mesh " + path.string() + ": not a binary glTF file (no 'glTF' magic)");
  if (ext == ".ply" || lower(head.substr(0, 3)) == "ply") check_ply_header(path);
  if (ext == ".ifc") check_ifc_schema(path);
}

}  // namespace ans::scene
