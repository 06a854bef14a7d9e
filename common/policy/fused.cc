#include "common/policy/fused.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "common/policy/perf_internal.h"

// The Fortran BLAS LibTorch itself calls (OpenBLAS here, through Debian's
// libblas.so.3 alternative): column-major.
extern "C" void sgemm_(const char* transa, const char* transb, const int* m, const int* n, const int* k,
                       const float* alpha, const float* a, const int* lda, const float* b, const int* ldb,
                       const float* beta, float* c, const int* ldc);

namespace law::policy {
namespace {

using torch::Tensor;
using torch::autograd::AutogradContext;
using torch::autograd::variable_list;
using Arr = Eigen::Map<Eigen::ArrayXf>;
using CArr = Eigen::Map<const Eigen::ArrayXf>;

// Row-major C [m, n] = alpha op(A) op(B) + beta C with op(A) [m, k], op(B) [k, n]
// and lda, ldb, ldc the row strides: the column-major C^T = op(B)^T op(A)^T.
void Gemm(bool ta, bool tb, int64_t m, int64_t n, int64_t k, float alpha, const float* a, int64_t lda, const float* b,
          int64_t ldb, float beta, float* c, int64_t ldc) {
  if (m == 0 || n == 0 || k == 0) {
    if (k == 0 && beta != 1)
      for (int64_t i = 0; i < m; ++i) Arr(c + i * ldc, n) *= beta;
    return;
  }
  const char t_b = tb ? 'T' : 'N', t_a = ta ? 'T' : 'N';
  const int M = static_cast<int>(n), N = static_cast<int>(m), K = static_cast<int>(k);
  const int LB = static_cast<int>(ldb), LA = static_cast<int>(lda), LC = static_cast<int>(ldc);
  sgemm_(&t_b, &t_a, &M, &N, &K, &alpha, b, &LB, a, &LA, &beta, c, &LC);
  NoteKernelFlops(2.0 * static_cast<double>(m) * static_cast<double>(n) * static_cast<double>(k));
}

void Check(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("fused kernel: ") + what);
}

Tensor Contiguous(const Tensor& t) {
  Check(t.device().is_cpu() && t.scalar_type() == torch::kFloat, "CPU float tensors only");
  return t.contiguous();
}

// The row of episode b's step t, walked forwards or backwards.
int64_t Row(const Packing& p, int64_t b, int64_t t, bool reverse) {
  return reverse ? p.start[b] + p.length[b] - 1 - t : p.start[b] + t;
}

std::vector<int64_t> Lengths(const AutogradContext* ctx) { return ctx->saved_data.at("lengths").toIntVector(); }

// ---- GRU: h = (1 - z) n + z h', r = s(x_r + W_hr h' + b_hr), z = s(x_z + W_hz h' + b_hz),
// n = tanh(x_n + r (W_hn h' + b_hn)). Kept per row for the backward pass: r, z, n, W_hn h' + b_hn.
struct GruFunction : torch::autograd::Function<GruFunction> {
  static Tensor forward(AutogradContext* ctx, Tensor gi, Tensor h0, Tensor w_hh, Tensor b_hh,
                        std::vector<int64_t> lengths) {
    const Packing p(lengths);
    gi = Contiguous(gi), h0 = Contiguous(h0), w_hh = Contiguous(w_hh), b_hh = Contiguous(b_hh);
    const int64_t H = w_hh.size(1), B = p.episodes();
    Check(gi.dim() == 2 && gi.size(0) == p.rows && gi.size(1) == 3 * H, "GRU input side is not [rows, 3H]");
    Check(h0.dim() == 2 && h0.size(0) == B && h0.size(1) == H, "GRU h0 is not [episodes, H]");
    Check(w_hh.size(0) == 3 * H && b_hh.numel() == 3 * H, "GRU weights are not [3H, H] and [3H]");
    Tensor out = torch::empty({p.rows, H}), cache = torch::empty({p.rows, 4 * H});
    Tensor state = torch::empty({B, H}), gh = torch::empty({B, 3 * H});
    const float *x = gi.data_ptr<float>(), *w = w_hh.data_ptr<float>(), *bh = b_hh.data_ptr<float>();
    float *o = out.data_ptr<float>(), *kc = cache.data_ptr<float>(), *hs = state.data_ptr<float>(),
          *g = gh.data_ptr<float>();
    for (int64_t i = 0; i < B; ++i) Arr(hs + i * H, H) = CArr(h0.data_ptr<float>() + p.order[i] * H, H);
    for (int64_t t = 0; t < p.longest; ++t) {
      const int64_t bs = p.active[t];
      Gemm(false, true, bs, 3 * H, H, 1, hs, H, w, H, 0, g, 3 * H);  // W_hh h' for the running episodes
      for (int64_t i = 0; i < bs; ++i) {
        const int64_t r = Row(p, p.order[i], t, false);
        const float *xr = x + r * 3 * H, *gr = g + i * 3 * H;
        float* c = kc + r * 4 * H;
        Arr rg(c, H), zg(c + H, H), ng(c + 2 * H, H), hn(c + 3 * H, H), h(hs + i * H, H);
        rg = (CArr(xr, H) + CArr(gr, H) + CArr(bh, H)).logistic();
        zg = (CArr(xr + H, H) + CArr(gr + H, H) + CArr(bh + H, H)).logistic();
        hn = CArr(gr + 2 * H, H) + CArr(bh + 2 * H, H);
        ng = (CArr(xr + 2 * H, H) + rg * hn).tanh();
        h = (1 - zg) * ng + zg * h;
        Arr(o + r * H, H) = h;
      }
    }
    ctx->save_for_backward({h0, w_hh, out, cache});
    ctx->saved_data["lengths"] = lengths;
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const Packing p(Lengths(ctx));
    const auto saved = ctx->get_saved_variables();
    const Tensor &h0 = saved[0], &w_hh = saved[1], &out = saved[2], &cache = saved[3];
    const Tensor dout = Contiguous(grads[0]);
    const int64_t H = w_hh.size(1), B = p.episodes();
    Tensor dgi = torch::empty({p.rows, 3 * H}), dgh = torch::empty({p.rows, 3 * H});
    Tensor prev = torch::empty({p.rows, H}), carry = torch::zeros({B, H}), step = torch::empty({B, 3 * H});
    Tensor dh_buf = torch::empty({H});
    const float *w = w_hh.data_ptr<float>(), *o = out.data_ptr<float>(), *kc = cache.data_ptr<float>(),
                *d = dout.data_ptr<float>(), *h0p = h0.data_ptr<float>();
    float *dx = dgi.data_ptr<float>(), *dg = dgh.data_ptr<float>(), *hp = prev.data_ptr<float>(),
          *cy = carry.data_ptr<float>(), *st = step.data_ptr<float>();
    Arr dh(dh_buf.data_ptr<float>(), H);
    for (int64_t t = p.longest - 1; t >= 0; --t) {
      const int64_t bs = p.active[t];
      for (int64_t i = 0; i < bs; ++i) {
        const int64_t b = p.order[i], r = Row(p, b, t, false);
        const float* before = t == 0 ? h0p + b * H : o + Row(p, b, t - 1, false) * H;
        Arr(hp + r * H, H) = CArr(before, H);
        const float* c = kc + r * 4 * H;
        CArr rg(c, H), zg(c + H, H), ng(c + 2 * H, H), hn(c + 3 * H, H), h_prev(before, H);
        dh = CArr(d + r * H, H) + CArr(cy + i * H, H);
        float *xr = dx + r * 3 * H, *sr = st + i * 3 * H;
        Arr dn(xr + 2 * H, H);
        dn = dh * (1 - zg) * (1 - ng * ng);
        Arr(xr + H, H) = dh * (h_prev - ng) * zg * (1 - zg);
        Arr(xr, H) = dn * hn * rg * (1 - rg);
        Arr(sr, 2 * H) = CArr(xr, 2 * H);
        Arr(sr + 2 * H, H) = dn * rg;
        Arr(dg + r * 3 * H, 3 * H) = CArr(sr, 3 * H);
        Arr(cy + i * H, H) = dh * zg;
      }
      Gemm(false, false, bs, H, 3 * H, 1, st, 3 * H, w, H, 1, cy, H);  // + W_hh^T of the gates' gradient
    }
    Tensor dh0 = torch::empty({B, H});
    for (int64_t i = 0; i < B; ++i) Arr(dh0.data_ptr<float>() + p.order[i] * H, H) = CArr(cy + i * H, H);
    Tensor dw = torch::empty({3 * H, H});
    Gemm(true, false, 3 * H, H, p.rows, 1, dg, 3 * H, hp, H, 0, dw.data_ptr<float>(), H);
    return {dgi, dh0, dw, dgh.sum(0), Tensor()};
  }
};

// ---- LSTM from zero states: c = f c' + i g, h = o tanh(c) with i, f, o = s(.) and
// g = tanh(.) of x + W_hh h' + b_hh. Kept per row: i, f, g, o, c, tanh(c).
struct LstmFunction : torch::autograd::Function<LstmFunction> {
  static Tensor forward(AutogradContext* ctx, Tensor gi, Tensor w_hh, Tensor b_hh, std::vector<int64_t> lengths,
                        bool reverse) {
    const Packing p(lengths);
    gi = Contiguous(gi), w_hh = Contiguous(w_hh), b_hh = Contiguous(b_hh);
    const int64_t H = w_hh.size(1), B = p.episodes();
    Check(gi.dim() == 2 && gi.size(0) == p.rows && gi.size(1) == 4 * H, "LSTM input side is not [rows, 4H]");
    Check(w_hh.size(0) == 4 * H && b_hh.numel() == 4 * H, "LSTM weights are not [4H, H] and [4H]");
    Tensor out = torch::empty({p.rows, H}), cache = torch::empty({p.rows, 6 * H});
    Tensor hstate = torch::zeros({B, H}), cstate = torch::zeros({B, H}), gh = torch::empty({B, 4 * H});
    Tensor sum_buf = torch::empty({4 * H});
    const float *x = gi.data_ptr<float>(), *w = w_hh.data_ptr<float>(), *bh = b_hh.data_ptr<float>();
    float *o = out.data_ptr<float>(), *kc = cache.data_ptr<float>(), *hs = hstate.data_ptr<float>(),
          *cs = cstate.data_ptr<float>(), *g = gh.data_ptr<float>();
    Arr sum(sum_buf.data_ptr<float>(), 4 * H);
    for (int64_t t = 0; t < p.longest; ++t) {
      const int64_t bs = p.active[t];
      Gemm(false, true, bs, 4 * H, H, 1, hs, H, w, H, 0, g, 4 * H);
      for (int64_t i = 0; i < bs; ++i) {
        const int64_t r = Row(p, p.order[i], t, reverse);
        float* k = kc + r * 6 * H;
        sum = CArr(x + r * 4 * H, 4 * H) + CArr(g + i * 4 * H, 4 * H) + CArr(bh, 4 * H);
        Arr ig(k, H), fg(k + H, H), gg(k + 2 * H, H), og(k + 3 * H, H), c(k + 4 * H, H), tc(k + 5 * H, H);
        ig = sum.head(H).logistic();
        fg = sum.segment(H, H).logistic();
        gg = sum.segment(2 * H, H).tanh();
        og = sum.tail(H).logistic();
        Arr cell(cs + i * H, H), h(hs + i * H, H);
        c = fg * cell + ig * gg;
        tc = c.tanh();
        cell = c;
        h = og * tc;
        Arr(o + r * H, H) = h;
      }
    }
    ctx->save_for_backward({w_hh, out, cache});
    ctx->saved_data["lengths"] = lengths;
    ctx->saved_data["reverse"] = reverse;
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const Packing p(Lengths(ctx));
    const bool reverse = ctx->saved_data.at("reverse").toBool();
    const auto saved = ctx->get_saved_variables();
    const Tensor &w_hh = saved[0], &out = saved[1], &cache = saved[2];
    const Tensor dout = Contiguous(grads[0]);
    const int64_t H = w_hh.size(1), B = p.episodes();
    Tensor dgi = torch::empty({p.rows, 4 * H}), prev = torch::empty({p.rows, H});
    Tensor carry_h = torch::zeros({B, H}), carry_c = torch::zeros({B, H}), step = torch::empty({B, 4 * H});
    Tensor buf = torch::empty({2 * H});
    const float *w = w_hh.data_ptr<float>(), *o = out.data_ptr<float>(), *kc = cache.data_ptr<float>(),
                *d = dout.data_ptr<float>();
    float *dx = dgi.data_ptr<float>(), *hp = prev.data_ptr<float>(), *ch = carry_h.data_ptr<float>(),
          *cc = carry_c.data_ptr<float>(), *st = step.data_ptr<float>();
    Arr dh(buf.data_ptr<float>(), H), dc(buf.data_ptr<float>() + H, H);
    for (int64_t t = p.longest - 1; t >= 0; --t) {
      const int64_t bs = p.active[t];
      for (int64_t i = 0; i < bs; ++i) {
        const int64_t b = p.order[i], r = Row(p, b, t, reverse);
        const float* k = kc + r * 6 * H;
        CArr ig(k, H), fg(k + H, H), gg(k + 2 * H, H), og(k + 3 * H, H), tc(k + 5 * H, H);
        float* sr = st + i * 4 * H;
        dh = CArr(d + r * H, H) + CArr(ch + i * H, H);
        dc = CArr(cc + i * H, H) + dh * og * (1 - tc * tc);
        if (t > 0) {
          const int64_t q = Row(p, b, t - 1, reverse);
          Arr(hp + r * H, H) = CArr(o + q * H, H);
          Arr(sr + H, H) = dc * CArr(kc + q * 6 * H + 4 * H, H) * fg * (1 - fg);
        } else {
          Arr(hp + r * H, H) = 0;
          Arr(sr + H, H) = 0;
        }
        Arr(sr, H) = dc * gg * ig * (1 - ig);
        Arr(sr + 2 * H, H) = dc * ig * (1 - gg * gg);
        Arr(sr + 3 * H, H) = dh * tc * og * (1 - og);
        Arr(dx + r * 4 * H, 4 * H) = CArr(sr, 4 * H);
        Arr(cc + i * H, H) = dc * fg;
      }
      Gemm(false, false, bs, H, 4 * H, 1, st, 4 * H, w, H, 0, ch, H);  // h' reaches the loss through the gates only
    }
    Tensor dw = torch::empty({4 * H, H});
    Gemm(true, false, 4 * H, H, p.rows, 1, dx, 4 * H, hp, H, 0, dw.data_ptr<float>(), H);
    return {dgi, dw, dgi.sum(0), Tensor(), Tensor()};
  }
};

// ---- attention within episodes; kept: the weights of every (query, key) pair.
struct AttentionFunction : torch::autograd::Function<AttentionFunction> {
  static Tensor forward(AutogradContext* ctx, Tensor q, Tensor k, Tensor v, std::vector<int64_t> q_lengths,
                        std::vector<int64_t> kv_lengths) {
    const Packing pq(q_lengths), pkv(kv_lengths);
    q = Contiguous(q), k = Contiguous(k), v = Contiguous(v);
    Check(pq.episodes() == pkv.episodes(), "attention over packings of different episode counts");
    const int64_t C = q.size(1), V = v.size(1), B = pq.episodes();
    Check(q.size(0) == pq.rows && k.size(0) == pkv.rows && v.size(0) == pkv.rows && k.size(1) == C,
          "attention inputs do not match their packings");
    int64_t pairs = 0;
    for (int64_t b = 0; b < B; ++b) pairs += pq.length[b] * pkv.length[b];
    Tensor out = torch::empty({pq.rows, V}), weights = torch::empty({pairs});
    const float scale = 1.0f / std::sqrt(static_cast<float>(C));
    float* wp = weights.data_ptr<float>();
    for (int64_t b = 0; b < B; ++b) {
      const int64_t T = pq.length[b], L = pkv.length[b];
      Gemm(false, true, T, L, C, scale, q.data_ptr<float>() + pq.start[b] * C, C,
           k.data_ptr<float>() + pkv.start[b] * C, C, 0, wp, L);
      for (int64_t t = 0; t < T; ++t) {
        Arr row(wp + t * L, L);
        row = (row - row.maxCoeff()).exp();
        row /= row.sum();
      }
      Gemm(false, false, T, V, L, 1, wp, L, v.data_ptr<float>() + pkv.start[b] * V, V, 0,
           out.data_ptr<float>() + pq.start[b] * V, V);
      wp += T * L;
    }
    ctx->save_for_backward({q, k, v, weights});
    ctx->saved_data["q_lengths"] = q_lengths;
    ctx->saved_data["kv_lengths"] = kv_lengths;
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const Packing pq(ctx->saved_data.at("q_lengths").toIntVector()),
        pkv(ctx->saved_data.at("kv_lengths").toIntVector());
    const auto saved = ctx->get_saved_variables();
    const Tensor &q = saved[0], &k = saved[1], &v = saved[2], &weights = saved[3];
    const Tensor dout = Contiguous(grads[0]);
    const int64_t C = q.size(1), V = v.size(1), B = pq.episodes();
    const float scale = 1.0f / std::sqrt(static_cast<float>(C));
    Tensor dq = torch::empty_like(q), dk = torch::empty_like(k), dv = torch::empty_like(v);
    int64_t most = 0;
    for (int64_t b = 0; b < B; ++b) most = std::max(most, pq.length[b] * pkv.length[b]);
    Tensor dw_buf = torch::empty({most});
    const float* wp = weights.data_ptr<float>();
    float* dw = dw_buf.data_ptr<float>();
    for (int64_t b = 0; b < B; ++b) {
      const int64_t T = pq.length[b], L = pkv.length[b];
      const float* go = dout.data_ptr<float>() + pq.start[b] * V;
      Gemm(false, true, T, L, V, 1, go, V, v.data_ptr<float>() + pkv.start[b] * V, V, 0, dw, L);
      Gemm(true, false, L, V, T, 1, wp, L, go, V, 0, dv.data_ptr<float>() + pkv.start[b] * V, V);
      for (int64_t t = 0; t < T; ++t) {  // the softmax's backward
        Arr g(dw + t * L, L);
        CArr w(wp + t * L, L);
        g = w * (g - (g * w).sum());
      }
      Gemm(false, false, T, C, L, scale, dw, L, k.data_ptr<float>() + pkv.start[b] * C, C, 0,
           dq.data_ptr<float>() + pq.start[b] * C, C);
      Gemm(true, false, L, C, T, scale, dw, L, q.data_ptr<float>() + pq.start[b] * C, C, 0,
           dk.data_ptr<float>() + pkv.start[b] * C, C);
      wp += T * L;
    }
    return {dq, dk, dv, Tensor(), Tensor()};
  }
};

}  // namespace

Packing::Packing(std::vector<int64_t> lengths) : length(std::move(lengths)) {
  const int64_t B = episodes();
  start.resize(B);
  for (int64_t b = 0; b < B; ++b) {
    Check(length[b] >= 1, "an episode of no steps");
    start[b] = rows;
    rows += length[b];
    longest = std::max(longest, length[b]);
  }
  order.resize(B);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int64_t a, int64_t b) { return length[a] > length[b]; });
  active.assign(longest, 0);
  for (int64_t b = 0; b < B; ++b)
    for (int64_t t = 0; t < length[b]; ++t) ++active[t];
}

Tensor Packing::EpisodeOfRow() const {
  Tensor out = torch::empty({rows}, torch::kLong);
  int64_t* e = out.data_ptr<int64_t>();
  for (int64_t b = 0; b < episodes(); ++b) std::fill(e + start[b], e + start[b] + length[b], b);
  return out;
}

Tensor GruRecurrence(const Tensor& gi, const Tensor& h0, const Tensor& w_hh, const Tensor& b_hh, const Packing& p) {
  return GruFunction::apply(gi, h0, w_hh, b_hh, p.length);
}

Tensor LstmRecurrence(const Tensor& gi, const Tensor& w_hh, const Tensor& b_hh, const Packing& p, bool reverse) {
  return LstmFunction::apply(gi, w_hh, b_hh, p.length, reverse);
}

Tensor EpisodeAttention(const Tensor& q, const Tensor& k, const Tensor& v, const Packing& pq, const Packing& pkv) {
  return AttentionFunction::apply(q, k, v, pq.length, pkv.length);
}

}  // namespace law::policy
