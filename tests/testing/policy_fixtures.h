// Policy test fixtures (target law_policy_testing, which links LibTorch).
#pragma once

#include <string>

#include "common/core/status.h"
#include "common/policy/policy.h"

namespace law::testing {

// Writes a parameter-free TorchScript encoder to `path`: it tiles its input
// channels `multiplier` times and average-pools to 4x4 ([N, C, S, S] ->
// [N, C * multiplier, 4, 4]). A template for plugging in a pretrained encoder, and
// the fixture the tests load by path.
core::Status WriteTileEncoder(const std::string& path, int multiplier);

// The smallest policy the training tests use (16x16 RGB-D, hidden 32, a
// 50-word vocabulary): fast to train, every part of the architecture present.
policy::PolicyConfig TinyPolicy(const std::string& model = "cma");

}  // namespace law::testing
