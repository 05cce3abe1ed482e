#pragma once
// Learning tests that run in float32 and in bf16 mixed precision (the default on CPUs with AMX-BF16):
// TEST_P(BothPrecisions, ...) sets the process precision for the test and restores it.
#include <gtest/gtest.h>

#include <string>

#include "agent/networks/precision.h"

namespace ans::trainer {

class BothPrecisions : public ::testing::TestWithParam<networks::Precision> {
 protected:
  networks::PrecisionOverride precision_{GetParam()};
};

inline std::string precision_test_name(const ::testing::TestParamInfo<networks::Precision>& p) {
  return networks::precision_name(p.param);
}

}  // namespace ans::trainer
