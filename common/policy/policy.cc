// LibTorch lives here and only here.
#include <torch/script.h>
#include <torch/torch.h>

#include <malloc.h>

#include <cmath>
#include <cstring>
#include <mutex>
#include <sstream>

#include "common/episodes/episode.h"
#include "common/policy/policy.h"

namespace law::policy {
namespace {

namespace nn = torch::nn;
using core::Result;
using core::Status;
using torch::Tensor;

constexpr char kWeightsMagic[] = "LAWPOLICY1\n";

// Small CNN trained end to end: [N, in, S, S] -> [N, out, 4, 4].
struct CnnEncoderImpl : nn::Module {
  nn::Sequential net;
  CnnEncoderImpl(int in, int out) {
    const int mid = std::max(64, std::min(out, 256));
    net = register_module(
        "net", nn::Sequential(nn::Conv2d(nn::Conv2dOptions(in, 32, 5).stride(2).padding(2)), nn::ReLU(),
                              nn::Conv2d(nn::Conv2dOptions(32, 64, 3).stride(2).padding(1)), nn::ReLU(),
                              nn::Conv2d(nn::Conv2dOptions(64, mid, 3).stride(2).padding(1)), nn::ReLU(),
                              nn::Conv2d(nn::Conv2dOptions(mid, out, 1)), nn::ReLU(),
                              nn::AdaptiveAvgPool2d(nn::AdaptiveAvgPool2dOptions({4, 4}))));
  }
  Tensor forward(const Tensor& x) { return net->forward(x); }
};
TORCH_MODULE(CnnEncoder);

// A visual encoder: the CNN, or a frozen TorchScript module loaded by path.
struct VisualEncoderImpl : nn::Module {
  CnnEncoder cnn{nullptr};
  std::shared_ptr<torch::jit::script::Module> script;
  nn::Embedding spatial{nullptr};  // one learned vector per 4x4 cell
  VisualEncoderImpl(int in, int out, int spatial_dim, const std::string& script_path) {
    if (script_path.empty()) {
      cnn = register_module("cnn", CnnEncoder(in, out));
    } else {
      script = std::make_shared<torch::jit::script::Module>(torch::jit::load(script_path));
      script->eval();
    }
    spatial = register_module("spatial", nn::Embedding(16, spatial_dim));
  }
  // [N, out + spatial, 16]
  Tensor forward(const Tensor& x) {
    Tensor f = cnn ? cnn->forward(x) : script->forward({x}).toTensor().detach();
    f = torch::adaptive_avg_pool2d(f, {4, 4}).flatten(2);
    Tensor s = spatial->weight.t().unsqueeze(0).expand({f.size(0), -1, -1});
    return torch::cat({f, s}, 1);
  }
};
TORCH_MODULE(VisualEncoder);

Tensor Attend(const Tensor& q, const Tensor& k, const Tensor& v, const Tensor& mask = {}) {
  // q [B, C], k [B, C, L], v [B, V, L] -> [B, V] (scaled dot product, masked positions excluded).
  Tensor logits = torch::einsum("nc,nci->ni", {q, k});
  if (mask.defined()) logits = logits - mask.to(torch::kFloat) * 1e8;
  Tensor attn = torch::softmax(logits / std::sqrt(static_cast<double>(k.size(1))), 1);
  return torch::einsum("ni,nci->nc", {attn, v});
}

struct Instruction {
  Tensor seq;    // [B, 2h, L]
  Tensor mask;   // [B, L] true at padding
  Tensor final;  // [B, 2h] final states (seq2seq)
  Tensor key;    // [B, 2h, L] text keys (cma)
};

struct StepOut {
  Tensor logits, progress, h1, h2;
};

// CMA and Seq2Seq share encoders and heads; Step differs.
struct NetImpl : nn::Module {
  PolicyConfig cfg;
  bool cma;
  nn::Embedding embed{nullptr};
  nn::LSTM lstm{nullptr};
  VisualEncoder depth_enc{nullptr}, rgb_enc{nullptr};
  nn::Linear depth_linear{nullptr}, rgb_linear{nullptr};
  nn::Embedding action_embed{nullptr};
  nn::GRUCell gru1{nullptr}, gru2{nullptr};
  nn::Linear state_q{nullptr}, text_q{nullptr}, compress{nullptr};
  nn::Conv1d text_k{nullptr}, rgb_kv{nullptr}, depth_kv{nullptr};
  nn::Linear action_head{nullptr}, progress_head{nullptr};

  NetImpl(const PolicyConfig& c, const Tensor& glove) : cfg(c), cma(c.model == "cma") {
    const int th2 = 2 * c.text_hidden;
    if (glove.defined())
      embed = register_module("embed", nn::Embedding::from_pretrained(glove, nn::EmbeddingFromPretrainedOptions().freeze(c.freeze_embeddings).padding_idx(0)));
    else
      embed = register_module("embed", nn::Embedding(nn::EmbeddingOptions(c.vocab_size, c.embed_dim).padding_idx(0)));
    lstm = register_module("lstm", nn::LSTM(nn::LSTMOptions(c.embed_dim, c.text_hidden).bidirectional(true).batch_first(true)));
    depth_enc = register_module("depth_enc", VisualEncoder(1, c.depth_channels, c.spatial_embed, c.depth_encoder_path));
    rgb_enc = register_module("rgb_enc", VisualEncoder(3, c.rgb_channels, c.spatial_embed, c.rgb_encoder_path));
    const int dch = c.depth_channels + c.spatial_embed, rch = c.rgb_channels + c.spatial_embed;
    depth_linear = register_module("depth_linear", nn::Linear(dch * 16, c.depth_out));
    rgb_linear = register_module("rgb_linear", nn::Linear(rch, c.rgb_out));
    action_embed = register_module("action_embed", nn::Embedding(kNumActions + 1, c.action_embed));
    const int state_in = c.rgb_out + c.depth_out + c.action_embed + (cma ? 0 : th2);
    gru1 = register_module("gru1", nn::GRUCell(state_in, c.hidden));
    if (cma) {
      state_q = register_module("state_q", nn::Linear(c.hidden, th2));
      text_k = register_module("text_k", nn::Conv1d(nn::Conv1dOptions(th2, th2, 1)));
      text_q = register_module("text_q", nn::Linear(th2, c.hidden / 2));
      rgb_kv = register_module("rgb_kv", nn::Conv1d(nn::Conv1dOptions(rch, c.hidden / 2 + c.rgb_out, 1)));
      depth_kv = register_module("depth_kv", nn::Conv1d(nn::Conv1dOptions(dch, c.hidden / 2 + c.depth_out, 1)));
      // state + text + rgb + depth + previous action: 512 + 256 + 256 + 128 + 32 = 1184 at the paper's sizes.
      compress = register_module("compress", nn::Linear(c.hidden + th2 + c.rgb_out + c.depth_out + c.action_embed, c.hidden));
      gru2 = register_module("gru2", nn::GRUCell(c.hidden, c.hidden));
    }
    action_head = register_module("action_head", nn::Linear(c.hidden, kNumActions));
    progress_head = register_module("progress_head", nn::Linear(c.hidden, 1));
    torch::NoGradGuard ng;
    nn::init::orthogonal_(action_head->weight, 0.01);
    nn::init::zeros_(action_head->bias);
  }

  Instruction EncodeInstruction(const Tensor& tokens) {  // [B, L] long
    Tensor lengths = (tokens != 0).sum(1).clamp_min(1);
    const int64_t L = lengths.max().item<int64_t>();
    Tensor t = tokens.narrow(1, 0, L);
    auto packed = nn::utils::rnn::pack_padded_sequence(embed->forward(t), lengths, /*batch_first=*/true, /*enforce_sorted=*/false);
    auto out = lstm->forward_with_packed_input(packed);
    Tensor seq = std::get<0>(nn::utils::rnn::pad_packed_sequence(std::get<0>(out), true, 0.0, L));
    Tensor hn = std::get<0>(std::get<1>(out));  // [2, B, h]
    Instruction ins;
    ins.seq = seq.permute({0, 2, 1}).contiguous();
    ins.mask = torch::arange(L).unsqueeze(0) >= lengths.unsqueeze(1);
    ins.final = torch::cat({hn[0], hn[1]}, 1);
    if (cma) ins.key = text_k->forward(ins.seq);
    return ins;
  }

  StepOut Step(const Tensor& depth_sp, const Tensor& rgb_sp, const Tensor& prev_idx, const Tensor& h1, const Tensor& h2,
               const Instruction& ins) {
    Tensor depth_in = torch::relu(depth_linear->forward(depth_sp.flatten(1)));
    Tensor rgb_in = torch::relu(rgb_linear->forward(rgb_sp.mean(2)));
    Tensor pa = action_embed->forward(prev_idx);
    StepOut o;
    if (!cma) {
      o.h1 = gru1->forward(torch::cat({ins.final, rgb_in, depth_in, pa}, 1), h1);
      o.h2 = h2;
      o.logits = action_head->forward(o.h1);
      o.progress = torch::tanh(progress_head->forward(o.h1)).squeeze(1);
      return o;
    }
    o.h1 = gru1->forward(torch::cat({rgb_in, depth_in, pa}, 1), h1);
    Tensor text = Attend(state_q->forward(o.h1), ins.key, ins.seq, ins.mask);
    auto rkv = rgb_kv->forward(rgb_sp).split_with_sizes({cfg.hidden / 2, cfg.rgb_out}, 1);
    auto dkv = depth_kv->forward(depth_sp).split_with_sizes({cfg.hidden / 2, cfg.depth_out}, 1);
    Tensor tq = text_q->forward(text);
    Tensor rgb_att = Attend(tq, rkv[0], rkv[1]);
    Tensor depth_att = Attend(tq, dkv[0], dkv[1]);
    Tensor x = torch::relu(compress->forward(torch::cat({o.h1, text, rgb_att, depth_att, pa}, 1)));
    o.h2 = gru2->forward(x, h2);
    o.logits = action_head->forward(o.h2);
    o.progress = torch::tanh(progress_head->forward(o.h2)).squeeze(1);
    return o;
  }
};
TORCH_MODULE(Net);

// The VLN-CE loss. logits [T, B, A], actions [T, B] long, mask [T, B] float (valid
// steps), weights [T, B] (inflection), progress_hat / progress [T, B].
struct LossTerms {
  Tensor total, action, progress;
};
// Per episode: sum_t w_t CE_t / sum_t w_t.
Tensor EpisodeCe(const Tensor& logp, const Tensor& actions, const Tensor& w) {
  Tensor ce = -logp.gather(2, actions.unsqueeze(2)).squeeze(2);  // [T, B]
  return (w * ce).sum(0) / w.sum(0).clamp_min(1e-8);
}

// With second labels (actions2, mask2 where present), an episode's action loss is
// the mean of its two label sets' losses.
LossTerms ComputeLoss(const Tensor& logits, const Tensor& actions, const Tensor& mask, const Tensor& weights,
                      const Tensor& progress_hat, const Tensor& progress, float alpha, const Tensor& actions2 = {},
                      const Tensor& weights2 = {}, const Tensor& has2 = {}) {
  Tensor logp = torch::log_softmax(logits, 2);
  Tensor per_episode = EpisodeCe(logp, actions, weights * mask);
  if (actions2.defined()) {
    Tensor second = EpisodeCe(logp, actions2, weights2 * mask);
    per_episode = (per_episode + has2 * second) / (1 + has2);
  }
  LossTerms l;
  l.action = per_episode.mean();
  l.progress = (mask * (progress_hat - progress).pow(2)).sum() / mask.sum().clamp_min(1.0);
  l.total = l.action + alpha * l.progress;
  return l;
}

class TorchPolicy : public Policy {
 public:
  TorchPolicy(const PolicyConfig& cfg, Net net) : cfg_(cfg), net_(std::move(net)) {
    std::vector<Tensor> params;
    for (auto& p : net_->parameters())
      if (p.requires_grad()) params.push_back(p);
    optimizer_ = std::make_unique<torch::optim::Adam>(params, torch::optim::AdamOptions(2.5e-4));
  }

  const PolicyConfig& config() const override { return cfg_; }
  int64_t num_parameters() const override {
    int64_t n = 0;
    for (const auto& p : net_->parameters()) n += p.numel();
    return n;
  }

  void ResetStates(int num_envs) override {
    h1_ = torch::zeros({num_envs, cfg_.hidden});
    h2_ = torch::zeros({num_envs, cfg_.hidden});
    instructions_.assign(num_envs, {});
  }

  Status StartEpisode(int env, const std::vector<int>& tokens) override {
    return Guard([&]() -> Status { return StartEpisodeImpl(env, tokens); });
  }
  Result<std::vector<int>> Act(const std::vector<int>& envs, const std::vector<const float*>& depth,
                               const std::vector<const uint8_t*>& rgb, const std::vector<int>& prev_action, bool sample,
                               core::Rng* rng) override {
    return Guard([&]() -> Result<std::vector<int>> { return ActImpl(envs, depth, rgb, prev_action, sample, rng); });
  }
  Result<TrainStats> TrainStep(const std::vector<const EpisodeData*>& batch, const LossParams& p) override {
    return Guard([&]() -> Result<TrainStats> { return TrainStepImpl(batch, p); });
  }
  Result<TrainStats> Evaluate(const std::vector<const EpisodeData*>& batch, const LossParams& p) override {
    return Guard([&]() -> Result<TrainStats> { return EvaluateImpl(batch, p); });
  }

  void SetLearningRate(double lr) override {
    for (auto& g : optimizer_->param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
  }


  std::string ExportWeights() const override {
    std::ostringstream archive_bytes;
    torch::serialize::OutputArchive archive;
    net_->save(archive);
    archive.save_to(archive_bytes);
    std::string arch = cfg_.Architecture(), json = cfg_.ToJson(), params = archive_bytes.str();
    std::string out(kWeightsMagic);
    auto put = [&out](const std::string& s) {
      uint64_t n = s.size();
      out.append(reinterpret_cast<const char*>(&n), 8);
      out.append(s);
    };
    put(arch);
    put(json);
    put(params);
    return out;
  }

  Status ImportWeights(const std::string& bytes) override {
    const size_t m = std::strlen(kWeightsMagic);
    if (bytes.size() < m || bytes.compare(0, m, kWeightsMagic) != 0)
      return Status::Corruption("policy weights: bad magic ({} bytes)", bytes.size());
    size_t off = m;
    std::string parts[3];
    for (auto& part : parts) {
      uint64_t n;
      if (bytes.size() - off < 8) return Status::Corruption("policy weights: truncated at byte {}", off);
      std::memcpy(&n, bytes.data() + off, 8);
      off += 8;
      if (bytes.size() - off < n) return Status::Corruption("policy weights: truncated ({} of {} bytes)", bytes.size(), off + n);
      part = bytes.substr(off, n);
      off += n;
    }
    if (parts[0] != cfg_.Architecture()) {
      auto other = PolicyConfig::FromJson(parts[1]);
      std::string diff = other.ok() ? cfg_.Diff(*other) : "the weights' config is unreadable";
      if (diff.empty()) diff = "architecture descriptions differ";
      return Status::InvalidArgument("policy weights are for another architecture: {} (this policy vs the weights)", diff);
    }
    try {
      std::istringstream in(parts[2]);
      torch::serialize::InputArchive archive;
      archive.load_from(in);
      net_->load(archive);
    } catch (const std::exception& e) {
      return Status::Corruption("policy weights: {}", std::string(e.what()).substr(0, 200));
    }
    return Status::Ok();
  }

  std::string ExportOptimizer() const override {
    std::ostringstream s;
    torch::serialize::OutputArchive archive;
    optimizer_->save(archive);
    archive.save_to(s);
    return s.str();
  }

  Status ImportOptimizer(const std::string& bytes) override {
    try {
      std::istringstream in(bytes);
      torch::serialize::InputArchive archive;
      archive.load_from(in);
      optimizer_->load(archive);
    } catch (const std::exception& e) {
      return Status::Corruption("optimizer state: {}", std::string(e.what()).substr(0, 200));
    }
    return Status::Ok();
  }

 private:
  // LibTorch reports shape and other runtime errors (e.g. a TorchScript encoder
  // whose output does not match the config) as exceptions: turn them into Status.
  template <typename F>
  static auto Guard(F&& f) -> decltype(f()) {
    try {
      return f();
    } catch (const std::exception& e) {
      return Status::Internal("policy: {}", std::string(e.what()).substr(0, 300));
    }
  }

  Status StartEpisodeImpl(int env, const std::vector<int>& tokens) {
    if (env < 0 || env >= static_cast<int>(instructions_.size()))
      return Status::InvalidArgument("env {} out of range [0, {}) (call ResetStates first)", env, instructions_.size());
    LAW_RETURN_IF_ERROR(CheckTokens(tokens));
    torch::NoGradGuard ng;
    net_->eval();
    instructions_[env] = net_->EncodeInstruction(TokensTensor({&tokens}));
    h1_[env].zero_();
    h2_[env].zero_();
    return Status::Ok();
  }

  Result<std::vector<int>> ActImpl(const std::vector<int>& envs, const std::vector<const float*>& depth,
                                   const std::vector<const uint8_t*>& rgb, const std::vector<int>& prev_action, bool sample,
                                   core::Rng* rng) {
    const int n = static_cast<int>(envs.size());
    if (depth.size() != envs.size() || rgb.size() != envs.size() || prev_action.size() != envs.size())
      return Status::InvalidArgument("Act: {} envs but {} depth, {} rgb, {} actions", n, depth.size(), rgb.size(), prev_action.size());
    if (sample && !rng) return Status::InvalidArgument("Act: sampling needs an rng");
    if (n == 0) return std::vector<int>{};
    for (int e : envs)
      if (e < 0 || e >= static_cast<int>(instructions_.size()) || !instructions_[e].seq.defined())
        return Status::InvalidArgument("Act: env {} has no episode started", e);
    torch::NoGradGuard ng;
    net_->eval();
    const int D = cfg_.depth_size, R = cfg_.rgb_size;
    Tensor d = torch::empty({n, 1, D, D});
    Tensor r = torch::empty({n, R, R, 3}, torch::kUInt8);
    for (int i = 0; i < n; ++i) {
      std::memcpy(d[i].data_ptr<float>(), depth[i], sizeof(float) * D * D);
      std::memcpy(r[i].data_ptr<uint8_t>(), rgb[i], static_cast<size_t>(R) * R * 3);
    }
    Tensor idx = torch::tensor(std::vector<int64_t>(envs.begin(), envs.end()));
    std::vector<int64_t> pa(n);
    for (int i = 0; i < n; ++i) pa[i] = prev_action[i] + 1;  // 0 = none
    Instruction ins = Gather(envs);
    StepOut o = net_->Step(net_->depth_enc->forward(d), net_->rgb_enc->forward(RgbToFloat(r)), torch::tensor(pa),
                           h1_.index_select(0, idx), h2_.index_select(0, idx), ins);
    h1_.index_copy_(0, idx, o.h1);
    h2_.index_copy_(0, idx, o.h2);
    Tensor probs = torch::softmax(o.logits, 1).contiguous();
    std::vector<int> out(n);
    for (int i = 0; i < n; ++i) {
      const float* p = probs[i].data_ptr<float>();
      if (sample) {
        double u = rng->Uniform(), acc = 0;
        int a = kNumActions - 1;
        for (int k = 0; k < kNumActions; ++k) {
          acc += p[k];
          if (u < acc) { a = k; break; }
        }
        out[i] = a;
      } else {
        out[i] = static_cast<int>(std::max_element(p, p + kNumActions) - p);
      }
    }
    return out;
  }


  Result<TrainStats> TrainStepImpl(const std::vector<const EpisodeData*>& batch, const LossParams& p) {
    net_->train();
    LAW_ASSIGN_OR_RETURN(auto fw, Forward(batch, p));
    optimizer_->zero_grad();
    fw.loss.total.backward();
    optimizer_->step();
    return fw.stats;
  }

  Result<TrainStats> EvaluateImpl(const std::vector<const EpisodeData*>& batch, const LossParams& p) {
    torch::NoGradGuard ng;
    net_->eval();
    LAW_ASSIGN_OR_RETURN(auto fw, Forward(batch, p));
    return fw.stats;
  }

  struct Forwarded {
    LossTerms loss;
    TrainStats stats;
  };

  Status CheckTokens(const std::vector<int>& tokens) const {
    for (int t : tokens)
      if (t < 0 || t >= cfg_.vocab_size) return Status::InvalidArgument("token {} outside the vocabulary of {}", t, cfg_.vocab_size);
    return Status::Ok();
  }

  static Tensor TokensTensor(const std::vector<const std::vector<int>*>& toks) {
    size_t L = 1;
    for (auto* t : toks) L = std::max(L, t->size());
    Tensor out = torch::zeros({static_cast<int64_t>(toks.size()), static_cast<int64_t>(L)}, torch::kLong);
    auto acc = out.accessor<int64_t, 2>();
    for (size_t b = 0; b < toks.size(); ++b)
      for (size_t i = 0; i < toks[b]->size(); ++i) acc[b][i] = (*toks[b])[i];
    return out;
  }

  static Tensor RgbToFloat(const Tensor& nhwc_u8) { return nhwc_u8.permute({0, 3, 1, 2}).to(torch::kFloat).div(255.0); }

  // Per-env instruction encodings padded to a common length.
  Instruction Gather(const std::vector<int>& envs) const {
    int64_t L = 0;
    for (int e : envs) L = std::max<int64_t>(L, instructions_[e].seq.size(2));
    std::vector<Tensor> seq, key, mask, fin;
    for (int e : envs) {
      const auto& in = instructions_[e];
      const int64_t pad = L - in.seq.size(2);
      seq.push_back(torch::constant_pad_nd(in.seq, {0, pad}));
      if (in.key.defined()) key.push_back(torch::constant_pad_nd(in.key, {0, pad}));
      mask.push_back(torch::constant_pad_nd(in.mask.to(torch::kInt), {0, pad}, 1).to(torch::kBool));
      fin.push_back(in.final);
    }
    Instruction out;
    out.seq = torch::cat(seq, 0);
    if (!key.empty()) out.key = torch::cat(key, 0);
    out.mask = torch::cat(mask, 0);
    out.final = torch::cat(fin, 0);
    return out;
  }

  Result<Forwarded> Forward(const std::vector<const EpisodeData*>& batch, const LossParams& p) {
    if (batch.empty()) return Status::InvalidArgument("empty training batch");
    const int B = static_cast<int>(batch.size());
    const int D = cfg_.depth_size, R = cfg_.rgb_size;
    int T = 0;
    for (const auto* e : batch) {
      if (e->steps <= 0) return Status::InvalidArgument("episode with {} steps in the batch", e->steps);
      if (e->depth.size() != static_cast<size_t>(e->steps) * D * D || e->rgb.size() != static_cast<size_t>(e->steps) * R * R * 3 ||
          e->prev_action.size() != static_cast<size_t>(e->steps) || e->oracle_action.size() != static_cast<size_t>(e->steps) ||
          e->progress.size() != static_cast<size_t>(e->steps))
        return Status::InvalidArgument("episode data does not match the policy's {}x{} depth / {}x{} RGB or its step count {}", D,
                                       D, R, R, e->steps);
      LAW_RETURN_IF_ERROR(CheckTokens(e->tokens));
      T = std::max(T, e->steps);
    }
    Tensor depth = torch::zeros({T, B, 1, D, D});
    Tensor rgb = torch::zeros({T, B, R, R, 3}, torch::kUInt8);
    Tensor prev = torch::zeros({T, B}, torch::kLong), act = torch::zeros({T, B}, torch::kLong);
    Tensor mask = torch::zeros({T, B}), weights = torch::zeros({T, B}), progress = torch::zeros({T, B});
    Tensor act2 = torch::zeros({T, B}, torch::kLong), weights2 = torch::zeros({T, B}), has2 = torch::zeros({B});
    auto a2 = act2.accessor<int64_t, 2>();
    auto w2a = weights2.accessor<float, 2>();
    bool any2 = false;
    auto pa = prev.accessor<int64_t, 2>(), aa = act.accessor<int64_t, 2>();
    auto ma = mask.accessor<float, 2>(), wa = weights.accessor<float, 2>(), pra = progress.accessor<float, 2>();
    std::vector<const std::vector<int>*> toks;
    for (int b = 0; b < B; ++b) {
      const EpisodeData& e = *batch[b];
      toks.push_back(&e.tokens);
      auto w = InflectionWeights(e.oracle_action, p.inflection_coef);
      const bool second = e.oracle_action_2.size() == static_cast<size_t>(e.steps);
      if (!e.oracle_action_2.empty() && !second)
        return Status::InvalidArgument("episode has {} second labels for {} steps", e.oracle_action_2.size(), e.steps);
      if (second) {
        any2 = true;
        has2[b] = 1.0f;
        auto w2 = InflectionWeights(e.oracle_action_2, p.inflection_coef);
        for (int t = 0; t < e.steps; ++t) {
          if (e.oracle_action_2[t] < 0 || e.oracle_action_2[t] >= kNumActions)
            return Status::InvalidArgument("episode step {}: second label {} out of range", t, e.oracle_action_2[t]);
          a2[t][b] = e.oracle_action_2[t];
          w2a[t][b] = w2[t];
        }
      }
      for (int t = 0; t < e.steps; ++t) {
        if (e.oracle_action[t] < 0 || e.oracle_action[t] >= kNumActions || e.prev_action[t] < -1 || e.prev_action[t] >= kNumActions)
          return Status::InvalidArgument("episode step {}: action out of range", t);
        float* dp = depth[t][b].data_ptr<float>();
        const uint16_t* src = e.depth.data() + static_cast<size_t>(t) * D * D;
        for (int i = 0; i < D * D; ++i) dp[i] = src[i] / 65535.0f;
        std::memcpy(rgb[t][b].data_ptr<uint8_t>(), e.rgb.data() + static_cast<size_t>(t) * R * R * 3, static_cast<size_t>(R) * R * 3);
        pa[t][b] = e.prev_action[t] + 1;
        aa[t][b] = e.oracle_action[t];
        ma[t][b] = 1;
        wa[t][b] = w[t];
        pra[t][b] = e.progress[t];
      }
    }
    Instruction ins = net_->EncodeInstruction(TokensTensor(toks));
    Tensor depth_sp = net_->depth_enc->forward(depth.view({T * B, 1, D, D})).view({T, B, -1, 16});
    Tensor rgb_sp = net_->rgb_enc->forward(RgbToFloat(rgb.view({T * B, R, R, 3}))).view({T, B, -1, 16});
    Tensor h1 = torch::zeros({B, cfg_.hidden}), h2 = torch::zeros({B, cfg_.hidden});
    std::vector<Tensor> logits, prog;
    for (int t = 0; t < T; ++t) {
      StepOut o = net_->Step(depth_sp[t], rgb_sp[t], prev[t], h1, h2, ins);
      h1 = o.h1;
      h2 = o.h2;
      logits.push_back(o.logits);
      prog.push_back(o.progress);
    }
    Tensor L = torch::stack(logits), P = torch::stack(prog);
    Forwarded f;
    f.loss = any2 ? ComputeLoss(L, act, mask, weights, P, progress, p.progress_alpha, act2, weights2, has2)
                  : ComputeLoss(L, act, mask, weights, P, progress, p.progress_alpha);
    f.stats.loss = f.loss.total.item<double>();
    f.stats.action_loss = f.loss.action.item<double>();
    f.stats.progress_loss = f.loss.progress.item<double>();
    f.stats.steps = static_cast<int>(mask.sum().item<float>());
    f.stats.accuracy = ((L.argmax(2) == act).to(torch::kFloat) * mask).sum().item<double>() / std::max(1, f.stats.steps);
    return f;
  }

  PolicyConfig cfg_;
  Net net_;
  std::unique_ptr<torch::optim::Adam> optimizer_;
  // Inference state per env slot.
  Tensor h1_, h2_;
  std::vector<Instruction> instructions_;
};

}  // namespace

double LossFromLogits(const std::vector<std::vector<std::vector<float>>>& logits, const std::vector<std::vector<int>>& actions,
                      const std::vector<std::vector<float>>& progress_hat, const std::vector<std::vector<float>>& progress,
                      const LossParams& params) {
  const int B = static_cast<int>(logits.size());
  int T = 0;
  for (const auto& l : logits) T = std::max(T, static_cast<int>(l.size()));
  Tensor L = torch::zeros({T, B, kNumActions}), A = torch::zeros({T, B}, torch::kLong);
  Tensor M = torch::zeros({T, B}), W = torch::zeros({T, B}), PH = torch::zeros({T, B}), P = torch::zeros({T, B});
  for (int b = 0; b < B; ++b) {
    auto w = InflectionWeights(actions[b], params.inflection_coef);
    for (size_t t = 0; t < logits[b].size(); ++t) {
      for (int k = 0; k < kNumActions; ++k) L[t][b][k] = logits[b][t][k];
      A[t][b] = actions[b][t];
      M[t][b] = 1;
      W[t][b] = w[t];
      PH[t][b] = progress_hat[b][t];
      P[t][b] = progress[b][t];
    }
  }
  return ComputeLoss(L, A, M, W, PH, P, params.progress_alpha).total.item<double>();
}

Result<std::unique_ptr<Policy>> Policy::Create(const PolicyConfig& cfg, uint64_t seed) {
  LAW_RETURN_IF_ERROR(cfg.Validate());
  // Training allocates and frees many multi-megabyte activation buffers per step;
  // with glibc's defaults each one is a fresh mmap and munmap, and a profile of
  // training showed ~30% of the time in the kernel's page-fault path. Keep them on
  // the heap for reuse instead.
  static std::once_flag malloc_once;
  std::call_once(malloc_once, [] {
    mallopt(M_MMAP_THRESHOLD, 512 << 20);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
  });
  torch::manual_seed(seed);
  Tensor glove;
  if (!cfg.glove_path.empty()) {
    LAW_ASSIGN_OR_RETURN(auto e, episodes::LoadEmbeddings(cfg.glove_path, cfg.vocab_size));
    if (e.dim != cfg.embed_dim)
      return Status::InvalidArgument("{}: embeddings have {} dimensions, the policy config says {}", cfg.glove_path, e.dim, cfg.embed_dim);
    glove = torch::from_blob(e.values.data(), {e.rows, e.dim}).clone();
  }
  try {
    Net net(cfg, glove);
    return std::unique_ptr<Policy>(new TorchPolicy(cfg, std::move(net)));
  } catch (const std::exception& e) {
    return Status::InvalidArgument("cannot build the policy (an encoder path?): {}", std::string(e.what()).substr(0, 300));
  }
}

core::Status WriteTileEncoder(const std::string& path, int multiplier) {
  try {
    torch::jit::Module m("TileEncoder");
    m.define(fmt::format(
        "def forward(self, x):\n"
        "    return torch.adaptive_avg_pool2d(x.repeat(1, {}, 1, 1), [4, 4])\n",
        multiplier));
    m.save(path);
  } catch (const std::exception& e) {
    return Status::IoError("cannot write TorchScript encoder '{}': {}", path, std::string(e.what()).substr(0, 200));
  }
  return Status::Ok();
}

}  // namespace law::policy
