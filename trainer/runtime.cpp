// trainer::init_runtime is agent/networks/runtime.cpp's networks::init_runtime (see trainer/runtime.h); this TU
// only keeps the header compiled with the trainer library.
#include "trainer/runtime.h"
