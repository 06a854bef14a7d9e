#include "tests/testing/policy_fixtures.h"

#include <torch/script.h>

namespace law::testing {

core::Status WriteTileEncoder(const std::string& path, int multiplier) {
  try {
    torch::jit::Module m("TileEncoder");
    m.define(
        fmt::format("def forward(self, x):\n"
                    "    return torch.adaptive_avg_pool2d(x.repeat(1, {}, 1, 1), [4, 4])\n",
                    multiplier));
    m.save(path);
  } catch (const std::exception& e) {
    return core::Status::IoError("cannot write TorchScript encoder '{}': {}", path,
                                 std::string(e.what()).substr(0, 200));
  }
  return core::Status::Ok();
}

}  // namespace law::testing
