#include "common/policy/perf.h"

#include <ATen/record_function.h>
#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>

#include "common/policy/perf_internal.h"

namespace law::policy {
namespace {

int ConvOut(int size, int kernel, int stride, int pad) { return (size + 2 * pad - kernel) / stride + 1; }

// Forward FLOPs of CnnEncoder(in, out) on an S x S image, and of its first convolution alone.
struct CnnFlops {
  double total = 0, first = 0;
};
CnnFlops CnnForwardFlops(int in, int out, int size) {
  const int mid = std::max(64, std::min(out, 256));  // as CnnEncoderImpl
  const double s1 = ConvOut(size, 5, 2, 2), s2 = ConvOut(s1, 3, 2, 1), s3 = ConvOut(s2, 3, 2, 1);
  CnnFlops f;
  f.first = 2.0 * s1 * s1 * 32 * in * 25;
  f.total = f.first + 2.0 * s2 * s2 * 64 * 32 * 9 + 2.0 * s3 * s3 * mid * 64 * 9 + 2.0 * s3 * s3 * out * mid;
  return f;
}

double GruCellFlops(int in, int hidden) { return 2.0 * 3 * hidden * (in + hidden); }

}  // namespace

SampleFlops FlopsPerSample(const PolicyConfig& c, int steps, int tokens) {
  const bool cma = c.model == "cma";
  const int H = c.hidden, th2 = 2 * c.text_hidden;
  const int dch = c.depth_channels + c.spatial_embed, rch = c.rgb_channels + c.spatial_embed;
  CnnFlops depth, rgb;
  if (c.depth_encoder_path.empty()) depth = CnnForwardFlops(1, c.depth_channels, c.depth_size);
  if (c.rgb_encoder_path.empty()) rgb = CnnForwardFlops(3, c.rgb_channels, c.rgb_size);
  double step = depth.total + rgb.total;
  step += 2.0 * dch * 16 * c.depth_out + 2.0 * rch * c.rgb_out;  // depth_linear, rgb_linear
  step += GruCellFlops(c.rgb_out + c.depth_out + c.action_embed + (cma ? 0 : th2), H);
  if (cma) {
    step += 2.0 * H * th2 + 2.0 * 2 * th2 * tokens;                                         // state_q, text attention
    step += 2.0 * th2 * (H / 2);                                                            // text_q
    step += 2.0 * 16 * rch * (H / 2 + c.rgb_out) + 2.0 * 16 * dch * (H / 2 + c.depth_out);  // visual keys/values
    step += 2.0 * 16 * (H / 2 + c.rgb_out) + 2.0 * 16 * (H / 2 + c.depth_out);              // visual attention
    step += 2.0 * (H + th2 + c.rgb_out + c.depth_out + c.action_embed) * H;                 // compress
    step += GruCellFlops(H, H);
  }
  step += 2.0 * H * (kNumActions + 1);  // action and progress heads
  // Per episode: the BiLSTM (two directions, 4 gates) and, for CMA, the text keys.
  double episode = 2 * 2.0 * 4 * c.text_hidden * (c.embed_dim + c.text_hidden) * tokens;
  if (cma) episode += 2.0 * th2 * th2 * tokens;
  SampleFlops f;
  f.forward = step + episode / std::max(1, steps);
  f.training = 3 * f.forward - depth.first - rgb.first;
  return f;
}

struct SgemmProbe::Matrices {
  torch::Tensor a, b, c;
};

SgemmProbe::SgemmProbe(int n) : n_(n), m_(std::make_unique<Matrices>()) {
  m_->a = torch::rand({n, n});
  m_->b = torch::rand({n, n});
  m_->c = torch::empty({n, n});
}

SgemmProbe::~SgemmProbe() = default;

void SgemmProbe::Run() { torch::mm_out(m_->c, m_->a, m_->b); }

// ---- OpProfiler
namespace {

using Clock = std::chrono::steady_clock;

// The live profiler's totals (one at a time), and the phase TrainStep is in.
struct Observed {
  std::mutex mu;
  OpProfile profile;
  std::map<std::string, OpTotals> ops;
};
std::atomic<Observed*> g_observed{nullptr};
thread_local int t_phase = -1;  // TrainPhase of this thread's operators, -1: outside a step
thread_local int t_depth = 0;
thread_local double t_flops = 0;  // the FLOPs counted on this thread so far

PhaseTotals* PhaseOf(OpProfile& p, int phase) {
  switch (phase) {
    case kPhaseForward:
      return &p.forward;
    case kPhaseBackward:
      return &p.backward;
    case kPhaseOptimizer:
      return &p.optimizer;
  }
  return nullptr;
}

int64_t Dim(const c10::IValue& v, int64_t d) {
  if (!v.isTensor()) return 0;
  const auto& t = v.toTensor();
  return d < t.dim() ? t.size(d) : 0;
}

// The output side of a convolution: prod((in + 2 pad - dil (k - 1) - 1) / stride + 1).
double ConvOutputCells(const at::Tensor& input, const at::Tensor& weight, const c10::IValue& stride,
                       const c10::IValue& pad, const c10::IValue& dil) {
  double cells = 1;
  const auto s = stride.toIntVector(), p = pad.toIntVector(), d = dil.toIntVector();
  for (int64_t i = 2; i < input.dim(); ++i) {
    const size_t k = static_cast<size_t>(i - 2);
    const int64_t st = s.size() > k ? s[k] : s.at(0), pd = p.size() > k ? p[k] : p.at(0),
                  dl = d.size() > k ? d[k] : d.at(0);
    cells *= static_cast<double>((input.size(i) + 2 * pd - dl * (weight.size(i) - 1) - 1) / st + 1);
  }
  return cells;
}

// FLOPs of the operators that multiply (2 per multiply-add), from their inputs'
// shapes; 0 for everything else, and for those nested in them (none multiply again).
double LeafFlops(const std::string& name, c10::ArrayRef<const c10::IValue> in) {
  try {
    if (name == "aten::mm" && in.size() >= 2) return 2.0 * Dim(in[0], 0) * Dim(in[0], 1) * Dim(in[1], 1);
    if ((name == "aten::addmm") && in.size() >= 3) return 2.0 * Dim(in[1], 0) * Dim(in[1], 1) * Dim(in[2], 1);
    if (name == "aten::bmm" && in.size() >= 2)
      return 2.0 * Dim(in[0], 0) * Dim(in[0], 1) * Dim(in[0], 2) * Dim(in[1], 2);
    if (name == "aten::baddbmm" && in.size() >= 3)
      return 2.0 * Dim(in[1], 0) * Dim(in[1], 1) * Dim(in[1], 2) * Dim(in[2], 2);
    if ((name == "aten::mv") && in.size() >= 2) return 2.0 * Dim(in[0], 0) * Dim(in[0], 1);
    const bool conv = name == "aten::convolution", back = name == "aten::convolution_backward";
    if ((conv && in.size() >= 9) || (back && in.size() >= 11)) {
      const int o = back ? 1 : 0;  // convolution_backward(grad_output, input, weight, ...)
      const at::Tensor& input = in[o].toTensor();
      const at::Tensor& weight = in[o + 1].toTensor();
      const double per_cell = 2.0 * static_cast<double>(weight.numel());  // out x in/groups x kernel
      const double forward = per_cell * input.size(0) * ConvOutputCells(input, weight, in[o + 3], in[o + 4], in[o + 5]);
      if (conv) return forward;
      const auto mask = in[10].toBoolList();
      return forward * ((mask.size() > 0 && mask[0]) + (mask.size() > 1 && mask[1]));
    }
  } catch (const std::exception&) {
  }
  return 0;
}

struct Context : at::ObserverContext {
  Clock::time_point t0;
  double flops0 = 0;
  bool top = false;
};

std::unique_ptr<at::ObserverContext> OnStart(const at::RecordFunction& fn) {
  Observed* o = g_observed.load();
  if (!o) return nullptr;
  if (fn.scope() == at::RecordScope::USER_SCOPE) return nullptr;  // TrainStep's phase marks (below)
  const int phase = t_phase;
  auto ctx = std::make_unique<Context>();
  ctx->top = t_depth == 0;
  ++t_depth;
  const std::string name = fn.name();
  const double flops = LeafFlops(name, fn.inputs());
  t_flops += flops;
  ctx->flops0 = t_flops - flops;
  {
    std::lock_guard<std::mutex> lock(o->mu);
    if (PhaseTotals* p = PhaseOf(o->profile, phase)) {
      if (fn.scope() == at::RecordScope::FUNCTION) ++p->dispatched;
      p->flops += flops;
    }
  }
  ctx->t0 = Clock::now();
  return ctx;
}

void OnEnd(const at::RecordFunction& fn, at::ObserverContext* c) {
  auto* ctx = static_cast<Context*>(c);
  if (!ctx) return;
  const double seconds = std::chrono::duration<double>(Clock::now() - ctx->t0).count();
  --t_depth;
  Observed* o = g_observed.load();
  if (!o || !ctx->top) return;
  const int phase = t_phase;
  std::lock_guard<std::mutex> lock(o->mu);
  PhaseTotals* p = PhaseOf(o->profile, phase);
  if (!p) return;
  ++p->ops;
  p->seconds += seconds;
  OpTotals& op = o->ops[fn.name()];
  ++op.calls;
  op.seconds += seconds;
  op.flops += t_flops - ctx->flops0;
}

}  // namespace

void NoteTrainStep() {
  if (Observed* o = g_observed.load()) {
    std::lock_guard<std::mutex> lock(o->mu);
    ++o->profile.steps;
  }
  t_phase = kPhaseForward;
}

void NoteTrainPhase(int phase) { t_phase = phase; }
int CurrentTrainPhase() { return t_phase; }

void NoteKernelFlops(double flops) {
  Observed* o = g_observed.load();
  if (!o) return;
  t_flops += flops;
  std::lock_guard<std::mutex> lock(o->mu);
  if (PhaseTotals* p = PhaseOf(o->profile, t_phase)) p->flops += flops;
}

OpProfiler::OpProfiler() {
  Observed* none = nullptr;
  if (!g_observed.compare_exchange_strong(none, new Observed)) std::abort();  // one at a time
  handle_ = at::addGlobalCallback(at::RecordFunctionCallback(&OnStart, &OnEnd).needsInputs(true));
}

OpProfiler::~OpProfiler() {
  at::removeCallback(handle_);
  delete g_observed.exchange(nullptr);
}

OpProfile OpProfiler::Read() const {
  Observed* o = g_observed.load();
  std::lock_guard<std::mutex> lock(o->mu);
  OpProfile p = o->profile;
  for (const auto& [name, op] : o->ops) {
    p.ops.push_back(op);
    p.ops.back().name = name;
  }
  std::sort(p.ops.begin(), p.ops.end(), [](const OpTotals& a, const OpTotals& b) { return a.seconds > b.seconds; });
  return p;
}

}  // namespace law::policy
