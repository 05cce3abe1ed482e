#include "common/process.h"

#include <unistd.h>

#include <cstdlib>

namespace ans {

void reexec_with_passive_omp(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  if (::setenv("OMP_WAIT_POLICY", "PASSIVE", 1) != 0) return;
  ::execv("/proc/self/exe", argv);
  // exec failed (no /proc): carry on with the default policy; the variable is set for child processes anyway.
}

}  // namespace ans
