#pragma once
// Minimal thread-safe logging to stderr: "[ans] LEVEL component: message".
#include <sstream>
#include <string>
#include <string_view>

namespace ans::log {

enum class Level { Debug = 0, Info = 1, Warn = 2, Error = 3, Off = 4 };

void set_level(Level level);
Level level();
Level parse_level(std::string_view name);  // throws ans::Error on an unknown name
void write(Level level, std::string_view component, std::string_view message);

template <typename... Args>
void emit(Level lvl, std::string_view component, const Args&... args) {
  if (lvl < level()) return;
  std::ostringstream os;
  (os << ... << args);
  write(lvl, component, os.str());
}

template <typename... Args> void debug(std::string_view c, const Args&... a) { emit(Level::Debug, c, a...); }
template <typename... Args> void info(std::string_view c, const Args&... a) { emit(Level::Info, c, a...); }
template <typename... Args> void warn(std::string_view c, const Args&... a) { emit(Level::Warn, c, a...); }
template <typename... Args> void error(std::string_view c, const Args&... a) { emit(Level::Error, c, a...); }

}  // namespace ans::log
