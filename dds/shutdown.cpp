#include "dds/shutdown.h"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <csignal>

#include "common/error.h"

namespace ans::dds {
namespace {

std::atomic<bool> g_requested{false};
std::atomic<int> g_signal{0};
std::atomic<bool> g_installed{false};
int g_pipe[2] = {-1, -1};
struct sigaction g_old_int {};
struct sigaction g_old_term {};
struct sigaction g_old_hup {};

// Async-signal-safe: an atomic store and a write() to a non-blocking pipe.
void on_signal(int sig) {
  g_signal.store(sig);
  g_requested.store(true);
  const char byte = 1;
  [[maybe_unused]] ssize_t n = ::write(g_pipe[1], &byte, 1);
}

}  // namespace

ShutdownSignal::ShutdownSignal() {
  require(!g_installed.exchange(true), "dds: ShutdownSignal is installed twice in one process");
  if (::pipe2(g_pipe, O_CLOEXEC | O_NONBLOCK) != 0) throw Error("dds: cannot create the shutdown pipe");
  g_requested.store(false);
  g_signal.store(0);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  ::sigaction(SIGINT, &sa, &g_old_int);
  ::sigaction(SIGTERM, &sa, &g_old_term);
  ::sigaction(SIGHUP, &sa, &g_old_hup);  // the terminal or ssh session went away: leave as cleanly
}

ShutdownSignal::~ShutdownSignal() {
  ::sigaction(SIGINT, &g_old_int, nullptr);
  ::sigaction(SIGTERM, &g_old_term, nullptr);
  ::sigaction(SIGHUP, &g_old_hup, nullptr);
  ::close(g_pipe[0]);
  ::close(g_pipe[1]);
  g_pipe[0] = g_pipe[1] = -1;
  g_installed.store(false);
}

bool ShutdownSignal::requested() { return g_requested.load(); }

int ShutdownSignal::signal_number() { return g_signal.load(); }

void ShutdownSignal::request() {
  g_requested.store(true);
  if (g_pipe[1] >= 0) {
    const char byte = 1;
    [[maybe_unused]] ssize_t n = ::write(g_pipe[1], &byte, 1);
  }
}

bool ShutdownSignal::wait_for(std::chrono::milliseconds timeout) {
  if (g_requested.load() || g_pipe[0] < 0) return g_requested.load();
  pollfd pfd{g_pipe[0], POLLIN, 0};
  ::poll(&pfd, 1, static_cast<int>(timeout.count()));
  return g_requested.load();
}

}  // namespace ans::dds
