#include "common/process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <sstream>
#include <vector>

#include "common/error.h"

namespace ans {

void reexec_with_passive_omp(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  if (::setenv("OMP_WAIT_POLICY", "PASSIVE", 1) != 0) return;
  ::execv("/proc/self/exe", argv);
  // exec failed (no /proc): carry on with the default policy; the variable is set for child processes anyway.
}

namespace {

bool write_all(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

[[noreturn]] void child_main(int fd, const std::function<std::string()>& work) {
  // A Ctrl-C or a SIGTERM to the group ends the child at once; the parent's handlers would act on its copies.
  ::signal(SIGINT, SIG_DFL);
  ::signal(SIGTERM, SIG_DFL);
  char status = 'E';
  std::string out;
  try {
    out = work();
    status = 'O';
  } catch (const std::exception& e) {
    out = e.what();
  } catch (...) {
    out = "unknown exception";
  }
  const bool ok = write_all(fd, &status, 1) && write_all(fd, out.data(), out.size());
  ::_exit(ok ? 0 : 3);
}

// fork() under one lock, so no other child of this process inherits the write end of a pipe (its reader would then
// wait for that child's end, not its own).
std::mutex& fork_lock() {
  static std::mutex m;
  return m;
}

}  // namespace

std::string run_in_child(const std::function<std::string()>& work, double timeout_s, const std::string& what,
                         const std::string& crash_note) {
  int fds[2];
  pid_t pid = -1;
  {
    std::lock_guard<std::mutex> lock(fork_lock());
    if (::pipe2(fds, O_CLOEXEC) != 0)
      throw Error(what + ": cannot create a pipe for the child process (" + std::strerror(errno) + ")");
    pid = ::fork();
    if (pid == 0) {
      ::close(fds[0]);
      child_main(fds[1], work);
    }
    ::close(fds[1]);
    if (pid < 0) {
      ::close(fds[0]);
      throw Error(what + ": cannot fork a child process (" + std::strerror(errno) + ")");
    }
  }
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                           timeout_s > 0.0 ? timeout_s : 0.0));
  std::string bytes;
  std::vector<char> chunk(1 << 16);
  bool timed_out = false;
  for (;;) {
    int wait_ms = -1;
    if (timeout_s > 0.0) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0) {
        timed_out = true;
        break;
      }
      wait_ms = static_cast<int>(std::min<long long>(left, 1000 * 1000));
    }
    pollfd p{fds[0], POLLIN, 0};
    const int r = ::poll(&p, 1, wait_ms);
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) continue;  // the deadline is checked above
    const ssize_t n = ::read(fds[0], chunk.data(), chunk.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // EOF (or an error: the child's status tells)
    bytes.append(chunk.data(), static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  if (timed_out) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) {
    std::ostringstream s;
    s << what << ": did not finish in " << timeout_s << " s (stopped)";
    throw Error(s.str());
  }
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = sigabbrev_np(sig);
    throw Error(what + ": " + crash_note + " (signal " + std::to_string(sig) + ", SIG" + (name ? name : "?") + ")");
  }
  if (bytes.empty() || (bytes[0] != 'O' && bytes[0] != 'E'))
    throw Error(what + ": the child process ended (exit status " + std::to_string(WEXITSTATUS(status)) +
                ") without a result");
  if (bytes[0] == 'E') throw Error(bytes.substr(1));
  bytes.erase(0, 1);
  return bytes;
}

}  // namespace ans
