#pragma once
// Process start-up that must happen before any library reads its environment.
namespace ans {

// libgomp (LibTorch's and OpenBLAS's thread pool) reads OMP_WAIT_POLICY once, when it is loaded, before main().
// Its default spins idle threads for a while at every barrier; on a machine whose cores are shared by a server,
// workers and a trainer, that spinning takes the cores from the others (measured: a SLAM update 2-4x slower in wall
// time under load, docs/BENCHMARKS.md "Training throughput"). So unless the user chose a policy, re-execute the
// program once with OMP_WAIT_POLICY=PASSIVE (same pid, same arguments). Call it only for processes that run network
// math: the re-exec repeats the start-up. Returns only if no re-exec happened
// (policy already set, or exec failed: then the process runs on with libgomp's default).
void reexec_with_passive_omp(char** argv);

}  // namespace ans

#include <functional>
#include <string>

namespace ans {

// Runs `work` in a forked child process and returns the bytes it returned, so that code which may crash or hang on
// bad input (a third-party file importer) costs this process one ans::Error instead of its life. The child runs
// only `work` (the parent's other threads do not exist there: `work` must not wait on locks they may hold, e.g. the
// logger's) and leaves with _exit. Throws ans::Error:
//  - `work` threw: its message, as it is;
//  - the child died of a signal: "<what>: <crash_note> (signal N, NAME)";
//  - it ran past `timeout_s` (> 0; 0 = no limit): it is killed, "<what>: did not finish in N s".
std::string run_in_child(const std::function<std::string()>& work, double timeout_s, const std::string& what,
                         const std::string& crash_note);

}  // namespace ans
