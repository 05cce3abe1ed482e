#pragma once
// Each subcommand group registers itself on the root app; main() is the only place that catches ans::Error.
#include <CLI/CLI.hpp>

namespace ans::cli {

void add_version_command(CLI::App& app);

}  // namespace ans::cli
