#pragma once
// The process-wide network set-up moved down to agent/networks/runtime.h (agent workers need it too); these names
// keep the trainer's callers working.
#include "agent/networks/runtime.h"

namespace ans::trainer {

using networks::init_runtime;
using networks::RuntimeConfig;
using networks::RuntimeInfo;

}  // namespace ans::trainer
