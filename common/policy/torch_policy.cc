// The torch-backed Policy: batched acting with recurrent state per environment,
// training on whole padded episodes, weights and optimizer bytes.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <optional>
#include <sstream>
#include <thread>

#include "common/core/fileio.h"
#include "common/core/framing.h"
#include "common/episodes/episode.h"
#include "common/policy/loss.h"
#include "common/policy/networks.h"
#include "common/policy/perf_internal.h"
#include "common/policy/policy.h"

namespace law::policy {
namespace {

using core::Result;
using core::Status;
using torch::Tensor;

// Weights are one core frame: architecture text, config JSON, LibTorch archive.
constexpr uint32_t kWeightsMagic = core::FourCC("LAWW");
constexpr uint32_t kWeightsVersion = 1;

// Encoder weights get a process-wide unique generation when a policy is made and
// at every ImportWeights: features carry theirs, so a policy refuses features made
// by another policy or before new weights.
uint64_t NextGeneration() {
  static std::atomic<uint64_t> next{1};
  return next++;
}

// "cpu", "cuda" or "cuda:N"; CUDA only when this LibTorch has it and a GPU is visible.
Result<torch::Device> ParseDevice(const std::string& name) {
  std::optional<torch::Device> d;
  try {
    d.emplace(name);
  } catch (const std::exception&) {
  }
  if (!d || !((d->is_cpu() && d->index() <= 0) || d->is_cuda()))  // LibTorch 1.13 parses "cpu:1" too
    return Status::InvalidArgument("device '{}' is not cpu, cuda or cuda:N", name);
  if (d->is_cuda()) {
    if (!torch::cuda::is_available())
      return Status::Unavailable(
          "device '{}': this LibTorch has no CUDA, or no GPU is visible (a CUDA build needs an upstream CUDA LibTorch "
          "through -DTorch_DIR, see the README's GPU section)",
          name);
    const int64_t n = static_cast<int64_t>(torch::cuda::device_count());
    if (d->has_index() && d->index() >= n)
      return Status::Unavailable("device '{}': only {} CUDA device(s) visible", name, n);
  }
  return *d;
}

class TorchPolicy : public Policy {
 public:
  // The net is built on the CPU (the same seed gives the same weights on every
  // device) and moved to `device` before the optimizer takes its parameters.
  TorchPolicy(const PolicyConfig& cfg, Net net, torch::Device device)
      : cfg_(cfg), net_(std::move(net)), device_(device) {
    if (!device_.is_cpu()) net_->MoveTo(device_);
    for (auto& p : net_->parameters())
      if (p.requires_grad()) trained_.push_back(p);
    optimizer_ = std::make_unique<torch::optim::Adam>(trained_, torch::optim::AdamOptions(2.5e-4));
  }

  const PolicyConfig& config() const override { return cfg_; }
  int64_t num_parameters() const override {
    int64_t n = 0;
    for (const auto& p : net_->parameters()) n += p.numel();
    return n;
  }
  int64_t num_trained_parameters() const override {
    int64_t n = 0;
    for (const auto& p : net_->parameters()) n += p.requires_grad() ? p.numel() : 0;
    return n;
  }

  void ResetStates(int num_envs) override {
    h1_ = torch::zeros({num_envs, cfg_.hidden}, OnDevice());
    h2_ = torch::zeros({num_envs, cfg_.hidden}, OnDevice());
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
  void SetGradClip(double max_norm) override { grad_clip_ = max_norm; }
  void SetTrainKernels(TrainKernels k) override { kernels_ = k; }
  TrainKernels train_kernels() const override { return fused() ? TrainKernels::kFused : TrainKernels::kEager; }

  Status CheckFinite() const override {
    try {
      // One sum a parameter, in double (no finite float32 values overflow it): a
      // NaN or an infinity anywhere makes the total non-finite. Only then are the
      // parameters looked at one by one, for the error.
      torch::NoGradGuard ng;
      std::vector<Tensor> sums;
      for (const auto& p : net_->parameters()) sums.push_back(p.sum(torch::kDouble));
      if (sums.empty() || std::isfinite(torch::stack(sums).sum().item<double>())) return Status::Ok();
      for (const auto& p : net_->named_parameters()) {
        torch::NoGradGuard ng;
        if (!torch::isfinite(p.value()).all().item<bool>())
          return Status::Corruption("policy: parameter '{}' has {} values that are not finite", p.key(),
                                    (~torch::isfinite(p.value())).sum().item<int64_t>());
      }
    } catch (const std::exception& e) {
      return Status::Internal("policy: {}", std::string(e.what()).substr(0, 300));
    }
    return Status::Ok();
  }

  std::string ExportWeights() const override {
    std::ostringstream archive_bytes;
    torch::serialize::OutputArchive archive;
    net_->save(archive);
    archive.save_to(archive_bytes);
    core::ByteWriter w;
    w.Bytes(cfg_.Architecture());
    w.Bytes(cfg_.ToJson());
    w.Bytes(device_.is_cpu() ? archive_bytes.str() : ArchiveToCpu(archive_bytes.str()));
    return core::EncodeFrame(kWeightsMagic, kWeightsVersion, w.data());
  }

  Status ImportWeights(const std::string& bytes) override {
    LAW_ASSIGN_OR_RETURN(core::FrameView frame,
                         core::DecodeFrame(bytes, kWeightsMagic, kWeightsVersion, "policy weights"));
    core::ByteReader r(frame.payload, "policy weights");
    LAW_ASSIGN_OR_RETURN(std::string_view arch, r.Bytes("architecture"));
    LAW_ASSIGN_OR_RETURN(std::string_view json, r.Bytes("config"));
    LAW_ASSIGN_OR_RETURN(std::string_view params, r.Bytes("parameters"));
    LAW_RETURN_IF_ERROR(r.ExpectEnd());
    if (arch != cfg_.Architecture()) {
      auto other = PolicyConfig::FromJson(std::string(json));
      return OtherArchitecture(other.ok() ? cfg_.Diff(*other) : "the weights' config is unreadable");
    }
    try {
      std::istringstream in{std::string(params)};
      torch::serialize::InputArchive archive;
      archive.load_from(in, device_);  // CPU bytes (or any device's) onto this policy's device
      ReplaceWeights([&] { net_->load(archive); });
    } catch (const std::exception& e) {
      return Status::Corruption("policy weights: {}", std::string(e.what()).substr(0, 200));
    }
    return Status::Ok();
  }

  Status CopyWeightsFrom(const ActingPolicy& other) override {
    const auto* src = dynamic_cast<const TorchPolicy*>(&other);
    if (!src) return Status::InvalidArgument("policy weights: copied from a policy of another kind");
    if (src->cfg_.Architecture() != cfg_.Architecture()) return OtherArchitecture(cfg_.Diff(src->cfg_));
    try {
      torch::NoGradGuard ng;
      // One architecture: the same tensors in the same order (what ExportWeights saves).
      std::vector<Tensor> from = src->net_->parameters(), to = net_->parameters();
      for (const auto& b : src->net_->buffers()) from.push_back(b);
      for (const auto& b : net_->buffers()) to.push_back(b);
      if (from.size() != to.size())
        return Status::Internal("policy weights: {} tensors to copy into {}", from.size(), to.size());
      for (size_t i = 0; i < to.size(); ++i)
        if (!from[i].sizes().equals(to[i].sizes()))
          return Status::Internal("policy weights: tensor {} of {} elements into {}", i, from[i].numel(),
                                  to[i].numel());
      ReplaceWeights([&] {
        for (size_t i = 0; i < to.size(); ++i) to[i].copy_(from[i]);
      });
    } catch (const std::exception& e) {
      return Status::Internal("policy weights: {}", std::string(e.what()).substr(0, 200));
    }
    return Status::Ok();
  }

  // `diff`: the fields of this policy's config against the weights'.
  static Status OtherArchitecture(std::string diff) {
    if (diff.empty()) diff = "architecture descriptions differ";
    return Status::InvalidArgument("policy weights are for another architecture: {} (this policy vs the weights)",
                                   diff);
  }

  // Runs `load`, which replaces the weights. Features stay current when the fixed
  // encoders' weights did not change (the learner restoring its weights after a
  // poisoned update, say); they are stale if `load` throws half-way.
  template <typename Load>
  void ReplaceWeights(Load&& load) {
    const std::vector<Tensor> before = FixedEncoderParameters();
    const uint64_t before_generation = generation_;
    generation_ = NextGeneration();
    load();
    const std::vector<Tensor> after = FixedEncoderParameters();
    bool same = before.size() == after.size();
    for (size_t i = 0; same && i < before.size(); ++i) same = torch::equal(before[i], after[i]);
    if (same) generation_ = before_generation;
  }

  // Parameters and buffers by name (what ExportWeights saves).
  std::vector<std::pair<std::string, Tensor>> NamedTensors() const {
    std::vector<std::pair<std::string, Tensor>> out;
    for (const auto& p : net_->named_parameters()) out.emplace_back(p.key(), p.value());
    for (const auto& b : net_->named_buffers()) out.emplace_back(b.key(), b.value());
    return out;
  }

  // Copies of the fixed (frozen CNN) encoders' parameters; TorchScript encoders
  // are not part of the weights.
  std::vector<Tensor> FixedEncoderParameters() const {
    std::vector<Tensor> out;
    for (const VisualEncoder* e : {&net_->depth_enc, &net_->rgb_enc})
      if ((*e)->cnn && (*e)->frozen)
        for (const auto& p : (*e)->cnn->parameters()) out.push_back(p.detach().clone());
    return out;
  }

  bool EncodersFixed() const override { return net_->depth_enc->fixed() && net_->rgb_enc->fixed(); }

  Result<std::vector<std::shared_ptr<const FixedFeatures>>> EncodeFixed(
      const std::vector<const EpisodeData*>& episodes) override {
    return Guard([&]() -> Result<std::vector<std::shared_ptr<const FixedFeatures>>> {
      if (!EncodersFixed())
        return Status::InvalidArgument("policy: the visual encoders are trained, their features change every step");
      std::vector<std::shared_ptr<const FixedFeatures>> out;
      if (episodes.empty()) return out;
      for (const auto* e : episodes) LAW_RETURN_IF_ERROR(CheckFrames(*e));
      torch::NoGradGuard ng;
      const Frames f = EncodeFrames(episodes);
      int64_t at = 0;
      for (const auto* e : episodes) {
        auto ff = std::make_shared<FixedFeatures>();
        ff->depth = f.depth.narrow(0, at, e->steps).clone();  // its own storage: the batch's is freed
        ff->rgb = f.rgb.narrow(0, at, e->steps).clone();
        ff->generation = generation_;
        at += e->steps;
        out.push_back(std::move(ff));
      }
      return out;
    });
  }

  size_t FeatureBytes(const FixedFeatures& f) const override {
    return static_cast<size_t>(f.depth.nbytes() + f.rgb.nbytes());
  }
  bool FeaturesCurrent(const FixedFeatures& f) const override { return f.generation == generation_; }

  std::string ExportOptimizer() const override {
    std::ostringstream s;
    torch::serialize::OutputArchive archive;
    optimizer_->save(archive);
    archive.save_to(s);
    return device_.is_cpu() ? s.str() : ArchiveToCpu(s.str());
  }

  Status ImportOptimizer(const std::string& bytes) override {
    try {
      std::istringstream in(bytes);
      torch::serialize::InputArchive archive;
      archive.load_from(in, device_);
      optimizer_->load(archive);
    } catch (const std::exception& e) {
      return Status::Corruption("optimizer state: {}", std::string(e.what()).substr(0, 200));
    }
    return Status::Ok();
  }

 private:
  // The fused kernels run on the CPU; on another device training takes the eager path.
  bool fused() const { return kernels_ == TrainKernels::kFused && device_.is_cpu(); }

  // Tensors are built on the CPU from the caller's data and moved with .to(device_),
  // a no-op on the CPU; results read on the host come back with .to(torch::kCPU).
  torch::TensorOptions OnDevice() const { return torch::TensorOptions().device(device_); }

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
    instructions_[env] = net_->EncodeInstruction(TokensTensor({&tokens}).to(device_));
    h1_[env].zero_();
    h2_[env].zero_();
    return Status::Ok();
  }

  Result<std::vector<int>> ActImpl(const std::vector<int>& envs, const std::vector<const float*>& depth,
                                   const std::vector<const uint8_t*>& rgb, const std::vector<int>& prev_action,
                                   bool sample, core::Rng* rng) {
    const int n = static_cast<int>(envs.size());
    if (depth.size() != envs.size() || rgb.size() != envs.size() || prev_action.size() != envs.size())
      return Status::InvalidArgument("Act: {} envs but {} depth, {} rgb, {} actions", n, depth.size(), rgb.size(),
                                     prev_action.size());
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
    d = d.to(device_);
    r = r.to(device_);
    Tensor idx = torch::tensor(std::vector<int64_t>(envs.begin(), envs.end())).to(device_);
    std::vector<int64_t> pa(n);
    for (int i = 0; i < n; ++i) pa[i] = prev_action[i] + 1;  // 0 = none
    // One step (T = 1) for the n envs, from and back to their recurrent states.
    NetOut o = net_->Forward(net_->EncodeDepth(d).unsqueeze(0), net_->EncodeRgb(r).unsqueeze(0),
                             torch::tensor(pa).to(device_).unsqueeze(0), h1_.index_select(0, idx),
                             h2_.index_select(0, idx), Gather(envs));
    h1_.index_copy_(0, idx, o.h1);
    h2_.index_copy_(0, idx, o.h2);
    Tensor probs = torch::softmax(o.logits[0], 1).to(torch::kCPU).contiguous();
    std::vector<int> out(n);
    for (int i = 0; i < n; ++i) {
      const float* p = probs[i].data_ptr<float>();
      if (sample) {
        double u = rng->Uniform(), acc = 0;
        int a = kNumActions - 1;
        for (int k = 0; k < kNumActions; ++k) {
          acc += p[k];
          if (u < acc) {
            a = k;
            break;
          }
        }
        out[i] = a;
      } else {
        out[i] = static_cast<int>(std::max_element(p, p + kNumActions) - p);
      }
    }
    return out;
  }

  Result<TrainStats> TrainStepImpl(const std::vector<const EpisodeData*>& batch, const LossParams& p) {
    struct PhaseMarks {  // for OpProfiler (perf.h)
      PhaseMarks() { NoteTrainStep(); }
      ~PhaseMarks() { NoteTrainPhase(kPhaseNone); }
    } marks;
    const ThreadsRestorer restore;
    net_->train();
    LAW_ASSIGN_OR_RETURN(auto fw, Forward(batch, p, /*gradients=*/true));
    NoteTrainPhase(kPhaseOptimizer);
    optimizer_->zero_grad();
    if (!std::isfinite(fw.stats.loss)) {  // e.g. a huge progress target squared: nothing to learn from
      fw.stats.skipped = true;
      fw.stats.grad_norm = NAN;
      return fw.stats;
    }
    if (fw.gradients.empty()) {  // the eager path: one graph for the whole batch
      NoteTrainPhase(kPhaseBackward);
      fw.loss.total.backward();
      NoteTrainPhase(kPhaseOptimizer);
    } else {  // the fused path's parts made their gradients: their sum, in part order
      for (size_t i = 0; i < trained_.size(); ++i)  // a view (of a squeezed weight's gradient) owns its storage
        if (const Tensor& g = fw.gradients[i]; g.defined()) trained_[i].mutable_grad() = g.is_view() ? g.clone() : g;
    }
    std::vector<Tensor> params;
    for (auto& t : trained_)
      if (t.grad().defined()) params.push_back(t);
    // The total norm before clipping (clip_grad_norm_ with an infinite bound only measures).
    const double bound = grad_clip_ > 0 ? grad_clip_ : std::numeric_limits<double>::infinity();
    fw.stats.grad_norm = torch::nn::utils::clip_grad_norm_(params, bound);
    if (!std::isfinite(fw.stats.grad_norm)) {
      optimizer_->zero_grad();
      fw.stats.skipped = true;
      return fw.stats;
    }
    optimizer_->step();
    return fw.stats;
  }

  Result<TrainStats> EvaluateImpl(const std::vector<const EpisodeData*>& batch, const LossParams& p) {
    const ThreadsRestorer restore;
    torch::NoGradGuard ng;
    net_->eval();
    LAW_ASSIGN_OR_RETURN(auto fw, Forward(batch, p, /*gradients=*/false));
    return fw.stats;
  }

  // The compute threads at construction, set again at destruction (the fused path
  // runs a step's last part on one).
  struct ThreadsRestorer {
    ThreadsRestorer() : threads(ComputeThreads()) {}
    ~ThreadsRestorer() {
      if (ComputeThreads() != threads) SetComputeThreads(threads);
    }
    int threads;
  };

  struct Forwarded {
    LossTerms loss;  // of the whole batch (eager: differentiable; fused: values only)
    TrainStats stats;
    // The fused path's gradients of the loss, one per trained_ parameter (undefined
    // where the loss does not depend on it); empty on the eager path.
    std::vector<Tensor> gradients;
  };

  Status CheckTokens(const std::vector<int>& tokens) const {
    for (int t : tokens)
      if (t < 0 || t >= cfg_.vocab_size)
        return Status::InvalidArgument("token {} outside the vocabulary of {}", t, cfg_.vocab_size);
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

  Status CheckFrames(const EpisodeData& e) const {
    const int D = cfg_.depth_size, R = cfg_.rgb_size;
    if (e.steps <= 0 || e.depth.size() != static_cast<size_t>(e.steps) * D * D ||
        e.rgb.size() != static_cast<size_t>(e.steps) * R * R * 3)
      return Status::InvalidArgument(
          "episode of {} steps has {} depth and {} RGB values, the policy takes {}x{} depth and {}x{} RGB frames",
          e.steps, e.depth.size(), e.rgb.size(), D, D, R, R);
    return Status::Ok();
  }

  // The episodes' frames packed one after another on the CPU: depth [frames, 1, D, D]
  // float in [0, 1], RGB [frames, R, R, 3] uint8 (CheckFrames passed); or, from
  // EncodeFrames, their encoder features [frames, C, 16] on the device.
  struct Frames {
    Tensor depth, rgb;
  };
  Frames EncodeFrames(const std::vector<const EpisodeData*>& episodes) {
    const Frames f = PackFrames(episodes);
    return {net_->depth_enc->Features(f.depth.to(device_)),
            net_->rgb_enc->Features(NetImpl::RgbInput(f.rgb.to(device_)))};
  }
  Frames PackFrames(const std::vector<const EpisodeData*>& episodes) const {
    const int D = cfg_.depth_size, R = cfg_.rgb_size;
    int64_t frames = 0;
    for (const auto* e : episodes) frames += e->steps;
    Frames f{torch::empty({frames, 1, D, D}), torch::empty({frames, R, R, 3}, torch::kUInt8)};
    float* depth_out = f.depth.data_ptr<float>();
    uint8_t* rgb_out = f.rgb.data_ptr<uint8_t>();
    for (const auto* e : episodes) {
      for (size_t i = 0; i < e->depth.size(); ++i) depth_out[i] = e->depth[i] / 65535.0f;
      depth_out += e->depth.size();
      std::memcpy(rgb_out, e->rgb.data(), e->rgb.size());
      rgb_out += e->rgb.size();
    }
    return f;
  }

  Result<Forwarded> Forward(const std::vector<const EpisodeData*>& batch, const LossParams& p, bool gradients) {
    if (batch.empty()) return Status::InvalidArgument("empty training batch");
    const int B = static_cast<int>(batch.size());
    int T = 0;
    std::vector<const EpisodeData*> to_encode;  // episodes without features
    for (const auto* e : batch) {
      if (e->steps <= 0) return Status::InvalidArgument("episode with {} steps in the batch", e->steps);
      if (e->prev_action.size() != static_cast<size_t>(e->steps) ||
          e->oracle_action.size() != static_cast<size_t>(e->steps) ||
          e->progress.size() != static_cast<size_t>(e->steps))
        return Status::InvalidArgument("episode data of {} steps has {} previous actions, {} labels, {} progress",
                                       e->steps, e->prev_action.size(), e->oracle_action.size(), e->progress.size());
      if (e->features) {
        if (!FeaturesCurrent(*e->features))
          return Status::InvalidArgument(
              "episode features were made by other encoder weights (another policy, or before ImportWeights)");
        if (e->features->depth.size(0) != e->steps || e->features->rgb.size(0) != e->steps)
          return Status::InvalidArgument("episode of {} steps has features of {} / {} frames", e->steps,
                                         e->features->depth.size(0), e->features->rgb.size(0));
      } else {
        LAW_RETURN_IF_ERROR(CheckFrames(*e));
        to_encode.push_back(e);
      }
      LAW_RETURN_IF_ERROR(CheckTokens(e->tokens));
      T = std::max(T, e->steps);
    }
    int64_t frames = 0;
    for (const auto* e : batch) frames += e->steps;
    Forwarded f;
    if (fused()) {
      LAW_RETURN_IF_ERROR(ForwardFused(batch, frames, p, gradients, &f));
    } else {
      LAW_RETURN_IF_ERROR(ForwardEager(batch, T, p, &f));
    }
    f.stats.loss = f.loss.total.item<double>();
    f.stats.action_loss = f.loss.action.item<double>();
    f.stats.progress_loss = f.loss.progress.item<double>();
    f.stats.steps = static_cast<int>(frames);
    f.stats.computed_steps = fused() ? static_cast<int>(frames) : T * B;
    return f;
  }

  // The episodes' frame features, one tensor each ([steps, C, 16]): theirs, or the
  // encoders' over their frames (only the valid frames: the encoders, most of a
  // step's cost when they are trained, do not run on padding), one pass for all.
  void Features(const std::vector<const EpisodeData*>& episodes, std::vector<Tensor>* depth, std::vector<Tensor>* rgb) {
    std::vector<const EpisodeData*> to_encode;
    for (const auto* e : episodes)
      if (!e->features) to_encode.push_back(e);
    Frames f;
    if (!to_encode.empty()) f = EncodeFrames(to_encode);
    int64_t at = 0;
    for (const auto* e : episodes) {
      if (e->features) {
        depth->push_back(e->features->depth);
        rgb->push_back(e->features->rgb);
      } else {
        depth->push_back(f.depth.narrow(0, at, e->steps));
        rgb->push_back(f.rgb.narrow(0, at, e->steps));
        at += e->steps;
      }
    }
  }

  // Some of a batch's episodes packed one after another (the fused kernels' layout;
  // the eager path places the whole batch's at [t, b]): per step the previous
  // action + 1, the labels, their loss weights (StepWeights) and shares of the
  // batch's action loss, the progress target; the frames' features; the tokens.
  struct Packed {
    std::vector<int64_t> lengths;
    Tensor depth_sp, rgb_sp;                // [rows, C, 16]
    Tensor prev, act, act2;                 // [rows] long
    Tensor weights, weights2, coef, coef2;  // [rows]
    Tensor progress;                        // [rows]
    Tensor tokens;                          // [episodes, L] long
    std::vector<float> has2;                // per episode: 1 with second labels
    bool any2 = false;
  };
  // `episodes` of a batch of `batch_size`: coef_t = w_t / (batch_size sum_t' w_t'),
  // halved where an episode has second labels (ComputeLoss's mean over episodes as
  // per-step weights, so that the parts of a batch add up to its loss).
  Result<Packed> Pack(const std::vector<const EpisodeData*>& episodes, int batch_size, const LossParams& p) {
    Packed k;
    int64_t rows = 0;
    for (const auto* e : episodes) {
      k.lengths.push_back(e->steps);
      rows += e->steps;
    }
    k.prev = torch::empty({rows}, torch::kLong);
    k.act = torch::empty({rows}, torch::kLong);
    k.act2 = torch::zeros({rows}, torch::kLong);
    k.weights = torch::empty({rows});
    k.weights2 = torch::zeros({rows});
    k.coef = torch::empty({rows});
    k.coef2 = torch::zeros({rows});
    k.progress = torch::empty({rows});
    int64_t *pa = k.prev.data_ptr<int64_t>(), *aa = k.act.data_ptr<int64_t>(), *a2 = k.act2.data_ptr<int64_t>();
    float *wa = k.weights.data_ptr<float>(), *w2a = k.weights2.data_ptr<float>(), *c1 = k.coef.data_ptr<float>(),
          *c2 = k.coef2.data_ptr<float>(), *pra = k.progress.data_ptr<float>();
    std::vector<const std::vector<int>*> toks;
    int64_t row = 0;
    for (const auto* ep : episodes) {
      const EpisodeData& e = *ep;
      toks.push_back(&e.tokens);
      const auto w = StepWeights(e.oracle_action, p);
      const bool second = e.oracle_action_2.size() == static_cast<size_t>(e.steps);
      if (!e.oracle_action_2.empty() && !second)
        return Status::InvalidArgument("episode has {} second labels for {} steps", e.oracle_action_2.size(), e.steps);
      k.has2.push_back(second ? 1.0f : 0.0f);
      k.any2 |= second;
      if (second) {
        const auto w2 = StepWeights(e.oracle_action_2, p);
        for (int t = 0; t < e.steps; ++t) {
          if (!agent::IsValidAction(e.oracle_action_2[t]))
            return Status::InvalidArgument("episode step {}: second label {} out of range", t, e.oracle_action_2[t]);
          a2[row + t] = e.oracle_action_2[t];
          w2a[row + t] = w2[t];
        }
      }
      for (int t = 0; t < e.steps; ++t) {
        if (!agent::IsValidAction(e.oracle_action[t]) ||
            (e.prev_action[t] != -1 && !agent::IsValidAction(e.prev_action[t])))
          return Status::InvalidArgument("episode step {}: action {} or previous action {} out of range", t,
                                         e.oracle_action[t], e.prev_action[t]);
        pa[row + t] = e.prev_action[t] + 1;
        aa[row + t] = e.oracle_action[t];
        wa[row + t] = w[t];
        pra[row + t] = e.progress[t];
      }
      const float share = 1.0f / (static_cast<float>(batch_size) * (1.0f + k.has2.back()));
      const float sum1 = std::max(1e-8f, std::accumulate(wa + row, wa + row + e.steps, 0.0f));
      const float sum2 = std::max(1e-8f, std::accumulate(w2a + row, w2a + row + e.steps, 0.0f));
      for (int64_t i = row; i < row + e.steps; ++i) {
        c1[i] = wa[i] / sum1 * share;
        c2[i] = w2a[i] / sum2 * share;
      }
      row += e.steps;
    }
    std::vector<Tensor> depth_f, rgb_f;
    Features(episodes, &depth_f, &rgb_f);
    k.depth_sp = net_->depth_enc->WithSpatial(torch::cat(depth_f, 0));
    k.rgb_sp = net_->rgb_enc->WithSpatial(torch::cat(rgb_f, 0));
    k.tokens = TokensTensor(toks);
    return k;
  }

  // The eager modules over [T, B], padded at the end of the shorter episodes
  // (padding does not change the valid steps' outputs; the loss masks it).
  Status ForwardEager(const std::vector<const EpisodeData*>& batch, int T, const LossParams& p, Forwarded* f) {
    const int B = static_cast<int>(batch.size());
    LAW_ASSIGN_OR_RETURN(Packed k, Pack(batch, B, p));
    Tensor where = torch::empty({k.prev.size(0)}, torch::kLong);  // packed row -> t * B + b
    int64_t* where_out = where.data_ptr<int64_t>();
    for (int b = 0; b < B; ++b)
      for (int t = 0; t < batch[b]->steps; ++t) *where_out++ = static_cast<int64_t>(t) * B + b;
    where = where.to(device_);
    auto place = [&](const Tensor& x) {  // [rows, ...] -> [T, B, ...], zeros at padding
      std::vector<int64_t> shape = x.sizes().vec();
      shape[0] = static_cast<int64_t>(T) * B;
      Tensor out = torch::zeros(shape, x.options()).index_copy(0, where, x);
      shape.erase(shape.begin());
      shape.insert(shape.begin(), {T, B});
      return out.view(shape);
    };
    const Tensor mask = place(torch::ones({k.prev.size(0)}, OnDevice()));
    const Tensor act = place(k.act.to(device_));
    const Tensor h0 = torch::zeros({B, cfg_.hidden}, OnDevice());
    NetOut o = net_->Forward(place(k.depth_sp), place(k.rgb_sp), place(k.prev.to(device_)), h0, h0,
                             net_->EncodeInstruction(k.tokens.to(device_)));
    const Tensor weights = place(k.weights.to(device_)), progress = place(k.progress.to(device_));
    f->loss = k.any2 ? ComputeLoss(o.logits, act, mask, weights, o.progress, progress, p.progress_alpha,
                                   place(k.act2.to(device_)), place(k.weights2.to(device_)),
                                   torch::tensor(k.has2).to(device_))
                     : ComputeLoss(o.logits, act, mask, weights, o.progress, progress, p.progress_alpha);
    f->stats.accuracy = ((o.logits.argmax(2) == act).to(torch::kFloat) * mask).sum().item<double>() /
                        std::max<int64_t>(1, k.prev.size(0));
    return Status::Ok();
  }

  // The fused kernels over packed episodes (no step computed for padding), the
  // batch split into parts of about equal steps, one per compute thread, each part
  // on its own thread with its own graph: its loss (its share of the batch's) and,
  // with `gradients`, its own gradients, added up in part order (the same sum
  // whichever thread finishes first). Each part runs its LibTorch operators on one
  // thread, so the parts use the cores instead of the operators.
  Status ForwardFused(const std::vector<const EpisodeData*>& batch, int64_t frames, const LossParams& p, bool gradients,
                      Forwarded* f) {
    const int B = static_cast<int>(batch.size());
    const int n = std::max(1, std::min(ComputeThreads(), B));
    // Longest first, each to the part with the fewest steps so far (ties: the lower).
    std::vector<int> order(B);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return batch[a]->steps > batch[b]->steps; });
    std::vector<std::vector<int>> members(n);
    std::vector<int64_t> load(n, 0);
    for (int b : order) {
      const int k = static_cast<int>(std::min_element(load.begin(), load.end()) - load.begin());
      members[k].push_back(b);
      load[k] += batch[b]->steps;
    }
    struct Part {
      std::vector<const EpisodeData*> episodes;  // in batch order
      LossTerms loss;
      Tensor correct;
      std::vector<Tensor> gradients;
      Status status;
    };
    std::vector<Part> parts(n);
    for (int k = 0; k < n; ++k) {
      std::sort(members[k].begin(), members[k].end());
      for (int b : members[k]) parts[k].episodes.push_back(batch[b]);
    }
    const bool grad_mode = torch::GradMode::is_enabled();
    const int outer = CurrentTrainPhase();  // a training step's phases (OpProfiler), or none
    auto run = [&](Part& part) {
      NoteTrainPhase(outer);
      part.status = Guard([&]() -> Status {
        torch::AutoGradMode mode(grad_mode);
        LAW_ASSIGN_OR_RETURN(Packed k, Pack(part.episodes, B, p));  // encodes what has no features: a graph per part
        const Packing packing(k.lengths);
        NetImpl::PackedOut o = net_->ForwardPacked(k.depth_sp, k.rgb_sp, k.prev, packing, k.tokens);
        part.loss = k.any2
                        ? ComputePackedLoss(o.logits, k.act, k.coef, o.progress, k.progress, p.progress_alpha, frames,
                                            k.act2, k.coef2)
                        : ComputePackedLoss(o.logits, k.act, k.coef, o.progress, k.progress, p.progress_alpha, frames);
        part.correct = (o.logits.argmax(1) == k.act).sum();
        if (gradients) {
          if (outer != kPhaseNone) NoteTrainPhase(kPhaseBackward);
          part.gradients = torch::autograd::grad({part.loss.total}, trained_, /*grad_outputs=*/{},
                                                 /*retain_graph=*/false, /*create_graph=*/false, /*allow_unused=*/true);
        }
        part.loss = {part.loss.total.detach(), part.loss.action.detach(), part.loss.progress.detach()};
        return Status::Ok();
      });
      NoteTrainPhase(outer);
    };
    // Each part's operators on its own thread, and the rest of the step (the sums,
    // the optimizer's small tensors) on one: waking the others costs more than they
    // save there. New threads take the setting up; the caller restores it.
    SetComputeThreads(1);
    std::vector<std::thread> workers;
    for (int k = 1; k < n; ++k) workers.emplace_back(run, std::ref(parts[k]));
    run(parts[0]);
    for (auto& w : workers) w.join();
    for (const Part& part : parts) LAW_RETURN_IF_ERROR(part.status);
    f->loss = parts[0].loss;
    Tensor correct = parts[0].correct;
    for (int k = 1; k < n; ++k) {
      f->loss.total = f->loss.total + parts[k].loss.total;
      f->loss.action = f->loss.action + parts[k].loss.action;
      f->loss.progress = f->loss.progress + parts[k].loss.progress;
      correct = correct + parts[k].correct;
    }
    f->stats.accuracy = correct.item<double>() / std::max<int64_t>(1, frames);
    if (gradients) {
      f->gradients = std::move(parts[0].gradients);
      for (int k = 1; k < n; ++k)
        for (size_t i = 0; i < f->gradients.size(); ++i) {
          const Tensor& g = parts[k].gradients[i];
          if (!g.defined()) continue;
          f->gradients[i] = f->gradients[i].defined() ? f->gradients[i] + g : g;
        }
    }
    return Status::Ok();
  }

  PolicyConfig cfg_;
  Net net_;
  torch::Device device_;
  std::vector<Tensor> trained_;  // the parameters training updates, in the optimizer's order
  std::unique_ptr<torch::optim::Adam> optimizer_;
  double grad_clip_ = 0;
  TrainKernels kernels_ = TrainKernels::kFused;
  uint64_t generation_ = NextGeneration();  // of the encoder weights (FixedFeatures)
  // Inference state per env slot.
  Tensor h1_, h2_;
  std::vector<Instruction> instructions_;
};

// A CPU policy holding `weights` (its config read from them: no files).
Result<std::unique_ptr<Policy>> PolicyOf(const std::string& weights, const std::string& what) {
  LAW_ASSIGN_OR_RETURN(core::FrameView frame, core::DecodeFrame(weights, kWeightsMagic, kWeightsVersion, what));
  core::ByteReader r(frame.payload, what);
  LAW_RETURN_IF_ERROR(r.Bytes("architecture").status());
  LAW_ASSIGN_OR_RETURN(std::string_view json, r.Bytes("config"));
  auto cfg = PolicyConfig::FromJson(std::string(json));
  if (!cfg.ok()) return cfg.status().WithContext(what);
  LAW_ASSIGN_OR_RETURN(auto p, Policy::Create(cfg->ForImport(), 0));
  LAW_RETURN_IF_ERROR(p->ImportWeights(weights).WithContext(what));
  return p;
}

}  // namespace

Result<std::string> AverageWeights(const std::vector<std::string>& weights) {
  if (weights.empty()) return Status::InvalidArgument("no weights to average");
  torch::NoGradGuard no_grad;
  LAW_ASSIGN_OR_RETURN(auto first, PolicyOf(weights[0], "weights 0"));
  auto& sum = static_cast<TorchPolicy&>(*first);
  const auto named = sum.NamedTensors();
  std::vector<Tensor> base, total;
  for (const auto& [name, t] : named) {
    base.push_back(t.detach().clone());
    total.push_back(torch::zeros_like(t));
  }
  // Weights 0 are the base: their differences from it are zero, so the sum starts at 1.
  for (size_t i = 1; i < weights.size(); ++i) {
    const std::string what = fmt::format("weights {}", i);
    LAW_ASSIGN_OR_RETURN(auto other, PolicyOf(weights[i], what));
    if (other->config().Architecture() != first->config().Architecture())
      return Status::InvalidArgument("{} are for another architecture than weights 0: {}", what,
                                     first->config().Diff(other->config()));
    const auto these = static_cast<TorchPolicy&>(*other).NamedTensors();
    for (size_t k = 0; k < named.size(); ++k) {
      if (these[k].first != named[k].first)
        return Status::InvalidArgument("{}: tensor {} is '{}', weights 0 have '{}'", what, k, these[k].first,
                                       named[k].first);
      if (!base[k].is_floating_point()) {
        named[k].second.copy_(these[k].second);  // counters: the last one's
        continue;
      }
      // The mean as base + mean(x_i - base): exact where every x_i equals the base.
      total[k].add_(these[k].second - base[k]);
    }
  }
  const double n = static_cast<double>(weights.size());
  for (size_t k = 0; k < named.size(); ++k)
    if (base[k].is_floating_point()) named[k].second.copy_(base[k] + total[k] / n);
  LAW_RETURN_IF_ERROR(sum.CheckFinite().WithContext("the average"));
  return sum.ExportWeights();
}

Result<std::string> NonFiniteWeights(const std::string& weights) {
  torch::NoGradGuard no_grad;
  LAW_ASSIGN_OR_RETURN(auto p, PolicyOf(weights, "policy weights"));
  for (auto& [name, t] : static_cast<TorchPolicy&>(*p).NamedTensors())
    if (t.is_floating_point()) t.fill_(std::numeric_limits<float>::quiet_NaN());
  return p->ExportWeights();
}

Result<std::vector<std::pair<std::string, std::vector<float>>>> WeightTensors(const std::string& weights) {
  LAW_ASSIGN_OR_RETURN(auto p, PolicyOf(weights, "policy weights"));
  std::vector<std::pair<std::string, std::vector<float>>> out;
  for (const auto& [name, t] : static_cast<TorchPolicy&>(*p).NamedTensors()) {
    Tensor f = t.detach().to(torch::kFloat).contiguous().reshape({-1});
    out.emplace_back(name, std::vector<float>(f.data_ptr<float>(), f.data_ptr<float>() + f.numel()));
  }
  return out;
}

void SetComputeThreads(int threads) { torch::set_num_threads(std::max(1, threads)); }
int ComputeThreads() { return torch::get_num_threads(); }

Result<std::unique_ptr<Policy>> Policy::Create(const PolicyConfig& cfg, uint64_t seed, const std::string& device) {
  LAW_RETURN_IF_ERROR(cfg.Validate());
  LAW_ASSIGN_OR_RETURN(torch::Device dev, ParseDevice(device));
  torch::manual_seed(seed);
  Tensor glove;
  if (!cfg.glove_path.empty()) {
    LAW_ASSIGN_OR_RETURN(auto e, episodes::LoadEmbeddings(cfg.glove_path, cfg.vocab_size));
    if (e.dim != cfg.embed_dim)
      return Status::InvalidArgument("{}: embeddings have {} dimensions, the policy config says {}", cfg.glove_path,
                                     e.dim, cfg.embed_dim);
    glove = torch::from_blob(e.values.data(), {e.rows, e.dim}).clone();
  }
  try {
    Net net(cfg, glove);
    if (!cfg.encoders_path.empty()) {
      if (!net->depth_enc->cnn || !net->rgb_enc->cnn)
        return Status::InvalidArgument("policy config: pretrained encoders ({}) with a TorchScript encoder",
                                       cfg.encoders_path);
      LAW_ASSIGN_OR_RETURN(std::string bytes, core::ReadFile(cfg.encoders_path));
      LAW_RETURN_IF_ERROR(
          LoadEncoders(bytes, cfg, net->depth_enc->cnn, net->rgb_enc->cnn).WithContext(cfg.encoders_path));
    }
    if (cfg.freeze_encoders)
      for (VisualEncoder* e : {&net->depth_enc, &net->rgb_enc})
        if ((*e)->cnn) {
          (*e)->frozen = true;
          for (auto& p : (*e)->cnn->parameters()) p.set_requires_grad(false);
        }
    return std::unique_ptr<Policy>(new TorchPolicy(cfg, std::move(net), dev));
  } catch (const std::exception& e) {
    return Status::InvalidArgument("cannot build the policy on {} (an encoder path?): {}", device,
                                   std::string(e.what()).substr(0, 300));
  }
}

}  // namespace law::policy
