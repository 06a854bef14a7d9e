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

policy::PolicyConfig TinyPolicy(const std::string& model) {
  policy::PolicyConfig c;
  c.model = model;
  c.hidden = 32;
  c.text_hidden = 16;
  c.depth_size = c.rgb_size = 16;
  c.depth_channels = c.rgb_channels = 8;
  c.spatial_embed = 4;
  c.depth_out = c.rgb_out = 8;
  c.action_embed = 8;
  c.vocab_size = 50;
  c.embed_dim = 8;
  return c;
}

}  // namespace law::testing
