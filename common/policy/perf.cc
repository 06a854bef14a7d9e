#include "common/policy/perf.h"

#include <torch/torch.h>

#include <algorithm>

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

}  // namespace law::policy
