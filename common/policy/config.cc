#include <nlohmann/json.hpp>
#include <sstream>

#include "common/policy/policy.h"

namespace law::policy {

using json = nlohmann::json;

PolicyConfig PolicyConfig::Paper() {
  PolicyConfig c;
  c.hidden = 512;
  c.text_hidden = 128;
  c.depth_size = 256;
  c.rgb_size = 224;
  c.depth_channels = 128;
  c.rgb_channels = 2048;
  c.spatial_embed = 64;
  c.depth_out = 128;
  c.rgb_out = 256;
  return c;
}

PolicyConfig PolicyConfig::ForImport() const {
  PolicyConfig c = *this;
  c.glove_path.clear();
  c.encoders_path.clear();
  return c;
}

std::string PolicyConfig::ToJson() const {
  json j;
  VisitFields(*this, [&](const char* key, const auto& value) { j[key] = value; });
  return j.dump();
}

core::Result<PolicyConfig> PolicyConfig::FromJson(const std::string& text) {
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return core::Status::Corruption("policy config is not a JSON object");
  PolicyConfig c;
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    VisitFields(c, [&](const char* key, const auto&) { known |= it.key() == key; });
    if (!known) return core::Status::InvalidArgument("policy config: unknown field '{}'", it.key());
  }
  try {
    VisitFields(c, [&](const char* key, auto& value) {
      if (j.contains(key)) j.at(key).get_to(value);
    });
  } catch (const json::exception& e) {
    return core::Status::InvalidArgument("policy config: {}", e.what());
  }
  LAW_RETURN_IF_ERROR(c.Validate());
  return c;
}

std::string PolicyConfig::Architecture() const {
  std::ostringstream s;
  s << "model=" << model << "\nhidden=" << hidden << "\ntext_hidden=" << text_hidden << "\nembed_dim=" << embed_dim
    << "\nvocab_size=" << vocab_size << "\ndepth_size=" << depth_size << "\nrgb_size=" << rgb_size
    << "\ndepth_channels=" << depth_channels << "\nrgb_channels=" << rgb_channels << "\nspatial_embed=" << spatial_embed
    << "\ndepth_out=" << depth_out << "\nrgb_out=" << rgb_out << "\naction_embed=" << action_embed
    << "\ndepth_encoder=" << (depth_encoder_path.empty() ? "cnn" : "torchscript")
    << "\nrgb_encoder=" << (rgb_encoder_path.empty() ? "cnn" : "torchscript") << "\n";
  return s.str();
}

std::string PolicyConfig::Diff(const PolicyConfig& other) const {
  std::istringstream a(Architecture()), b(other.Architecture());
  std::string la, lb, out;
  while (std::getline(a, la) && std::getline(b, lb))
    if (la != lb) {
      auto eq = la.find('=');
      out += (out.empty() ? "" : ", ") + la.substr(0, eq) + " " + la.substr(eq + 1) + " vs " + lb.substr(eq + 1);
    }
  return out;
}

core::Status PolicyConfig::Validate() const {
  if (model != "cma" && model != "seq2seq")
    return core::Status::InvalidArgument("policy model '{}' (cma or seq2seq)", model);
  auto positive = [](const char* name, int v) -> core::Status {
    if (v <= 0) return core::Status::InvalidArgument("policy config: {} must be positive, got {}", name, v);
    return core::Status::Ok();
  };
  for (auto [n, v] : {std::pair{"hidden", hidden},
                      {"text_hidden", text_hidden},
                      {"embed_dim", embed_dim},
                      {"vocab_size", vocab_size},
                      {"depth_channels", depth_channels},
                      {"rgb_channels", rgb_channels},
                      {"spatial_embed", spatial_embed},
                      {"depth_out", depth_out},
                      {"rgb_out", rgb_out},
                      {"action_embed", action_embed}})
    LAW_RETURN_IF_ERROR(positive(n, v));
  if (depth_size < 16 || rgb_size < 16)
    return core::Status::InvalidArgument("policy config: image sizes must be >= 16 (depth {}, rgb {})", depth_size,
                                         rgb_size);
  if (hidden % 2) return core::Status::InvalidArgument("policy config: hidden must be even, got {}", hidden);
  return core::Status::Ok();
}

std::vector<float> InflectionWeights(const std::vector<int>& actions, float coef) {
  std::vector<float> w(actions.size(), 1.0f);
  for (size_t t = 0; t < actions.size(); ++t)
    if (t == 0 || actions[t] != actions[t - 1]) w[t] = coef;
  return w;
}

std::vector<float> StepWeights(const std::vector<int>& actions, const LossParams& params) {
  auto w = InflectionWeights(actions, params.inflection_coef);
  for (size_t t = 0; t < actions.size(); ++t)
    if (actions[t] == static_cast<int>(agent::Action::kStop)) w[t] *= params.stop_weight;
  return w;
}

}  // namespace law::policy
