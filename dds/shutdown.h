#pragma once
// SIGINT/SIGTERM/SIGHUP -> a flag the main loop polls, so destructors run and participants leave the DDS graph cleanly
// (a killed participant leaves fastrtps_* / fast_datasharing_* files in /dev/shm).
#include <chrono>

namespace ans::dds {

// Installs the handlers for its lifetime (one per process; the previous handlers come back on destruction).
class ShutdownSignal {
 public:
  ShutdownSignal();
  ~ShutdownSignal();
  ShutdownSignal(const ShutdownSignal&) = delete;
  ShutdownSignal& operator=(const ShutdownSignal&) = delete;

  static bool requested();
  // Blocks until a signal arrives or request() is called, at most `timeout`; returns requested().
  static bool wait_for(std::chrono::milliseconds timeout);
  // Asks for shutdown from the program itself (a fatal error in a service thread, a test).
  static void request();
  // The signal that arrived (0 when none or request() was used).
  static int signal_number();
};

}  // namespace ans::dds
