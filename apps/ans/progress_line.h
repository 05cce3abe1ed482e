#pragma once
// A progress line that suits where it goes (issue 31): on a terminal, one live line rewritten in place (carriage
// return) every `tty_interval`; into a file or pipe (a log), one plain line every `log_interval`, so a 20-minute
// run leaves a few hundred short lines instead of one line of hundreds of KB.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace ans::cli {

class ProgressLine {
 public:
  using Clock = std::chrono::steady_clock;
  explicit ProgressLine(std::FILE* out = stderr, Clock::duration tty_interval = std::chrono::milliseconds(500),
                        Clock::duration log_interval = std::chrono::seconds(10))
      : out_(out), tty_(isatty(fileno(out)) != 0), interval_(tty_ ? tty_interval : log_interval) {}
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  ~ProgressLine() { finish(); }

  // Whether a line is due now (call before formatting one).
  bool due() const { return Clock::now() - last_ >= interval_; }
  void print(const std::string& text) {
    last_ = Clock::now();
    if (tty_) {
      std::fprintf(out_, "\r%s   ", text.c_str());
      live_ = true;
    } else {
      std::fprintf(out_, "%s\n", text.c_str());
    }
    std::fflush(out_);
  }
  // Ends the live line (a newline) on a terminal; nothing otherwise.
  void finish() {
    if (live_) std::fprintf(out_, "\n");
    live_ = false;
  }

 private:
  std::FILE* out_;
  bool tty_;
  Clock::duration interval_;
  Clock::time_point last_ = Clock::now();  // the first line after one interval, not at the first step
  bool live_ = false;
};

}  // namespace ans::cli
