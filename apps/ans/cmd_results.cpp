// `ans results --run NAME=DIR ... [--markdown FILE] [--html FILE]`: the comparison of runs on the same episodes
// (`ans explore --out DIR` or `ans eval --report DIR` folders): Cov / %Cov with 95% intervals, overall and per
// size class, and %Cov against steps (eval/compare.h). scripts/paper_table.sh writes docs/RESULTS.md with it.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "apps/ans/commands.h"
#include "common/error.h"
#include "common/files.h"
#include "eval/compare.h"

namespace ans::cli {

void add_results_command(CLI::App& app) {
  struct Args {
    std::vector<std::string> runs;
    std::string markdown, html, title = "ans results";
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("results", "Compare explore/eval result folders: Cov, %Cov with 95% intervals");
  cmd->add_option("--run", a->runs, "NAME=DIR (repeatable): an `ans explore --out` or `ans eval --report` folder")
      ->required();
  cmd->add_option("--markdown", a->markdown, "write the table as Markdown here (else print it)");
  cmd->add_option("--html", a->html, "write the table and the %Cov-vs-steps curves as one HTML page here");
  cmd->add_option("--title", a->title, "the HTML page's title")->capture_default_str();
  cmd->callback([a] {
    std::vector<eval::RunResults> runs;
    for (const auto& r : a->runs) {
      const auto eq = r.find('=');
      require(eq != std::string::npos && eq > 0 && eq + 1 < r.size(), "results: --run '" + r + "' is not NAME=DIR");
      runs.push_back(eval::read_results(r.substr(0, eq), r.substr(eq + 1)));
    }
    const std::string md = eval::results_markdown(runs);
    if (a->markdown.empty()) {
      std::printf("%s", md.c_str());
    } else {
      write_text_file(a->markdown, md);
    }
    if (!a->html.empty()) write_text_file(a->html, eval::results_html(runs, a->title));
  });
}

}  // namespace ans::cli
