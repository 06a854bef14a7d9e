// Policy test fixtures (target law_policy_testing, which links LibTorch).
#pragma once

#include <string>

#include "common/core/status.h"

namespace law::testing {

// Writes a parameter-free TorchScript encoder to `path`: it tiles its input
// channels `multiplier` times and average-pools to 4x4 ([N, C, S, S] ->
// [N, C * multiplier, 4, 4]). A template for plugging in a pretrained encoder, and
// the fixture the tests load by path.
core::Status WriteTileEncoder(const std::string& path, int multiplier);

}  // namespace law::testing
