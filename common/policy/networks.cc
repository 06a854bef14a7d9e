#include "common/policy/networks.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace law::policy {
namespace {

namespace nn = torch::nn;
using torch::Tensor;

// Scaled dot-product attention weights over the last dimension, masked positions excluded.
Tensor AttentionWeights(const Tensor& logits, int64_t channels, const Tensor& mask = {}) {
  Tensor l = mask.defined() ? logits - mask.to(torch::kFloat) * 1e8 : logits;
  return torch::softmax(l / std::sqrt(static_cast<double>(channels)), -1);
}

// One key set per frame (visual): q [N, C], k [N, C, L], v [N, V, L] -> [N, V].
Tensor AttendPerFrame(const Tensor& q, const Tensor& k, const Tensor& v) {
  Tensor w = AttentionWeights(torch::einsum("nc,ncl->nl", {q, k}), k.size(1));
  return torch::einsum("nl,nvl->nv", {w, v});
}

// One key set per episode (text), queried at every step: q [T, B, C], k [B, C, L],
// v [B, V, L], mask [B, L] true at padding -> [T, B, V].
Tensor AttendPerEpisode(const Tensor& q, const Tensor& k, const Tensor& v, const Tensor& mask) {
  Tensor w = AttentionWeights(torch::einsum("tbc,bcl->tbl", {q, k}), k.size(1), mask.unsqueeze(0));
  return torch::einsum("tbl,bvl->tbv", {w, v});
}

// The fused GRU over a sequence with a GRUCell's weights (the same gate layout):
// x [T, B, in], h [B, H] -> outputs [T, B, H]. The input projections of all T steps
// are one matrix product; only the recurrent part runs step by step.
Tensor RunGru(const nn::GRUCell& cell, const Tensor& x, const Tensor& h) {
  auto out = torch::gru(x, h.unsqueeze(0), {cell->weight_ih, cell->weight_hh, cell->bias_ih, cell->bias_hh},
                        /*has_biases=*/true, /*num_layers=*/1, /*dropout=*/0.0, cell->is_training(),
                        /*bidirectional=*/false, /*batch_first=*/false);
  return std::get<0>(out);
}

}  // namespace

CnnEncoderImpl::CnnEncoderImpl(int in, int out) {
  const int mid = std::max(64, std::min(out, 256));
  net = register_module("net", nn::Sequential(nn::Conv2d(nn::Conv2dOptions(in, 32, 5).stride(2).padding(2)), nn::ReLU(),
                                              nn::Conv2d(nn::Conv2dOptions(32, 64, 3).stride(2).padding(1)), nn::ReLU(),
                                              nn::Conv2d(nn::Conv2dOptions(64, mid, 3).stride(2).padding(1)),
                                              nn::ReLU(), nn::Conv2d(nn::Conv2dOptions(mid, out, 1)), nn::ReLU(),
                                              nn::AdaptiveAvgPool2d(nn::AdaptiveAvgPool2dOptions({4, 4}))));
}

VisualEncoderImpl::VisualEncoderImpl(int in, int out, int spatial_dim, const std::string& script_path) {
  if (script_path.empty()) {
    cnn = register_module("cnn", CnnEncoder(in, out));
  } else {
    script = std::make_shared<torch::jit::script::Module>(torch::jit::load(script_path));
    script->eval();
  }
  spatial = register_module("spatial", nn::Embedding(16, spatial_dim));
}

Tensor VisualEncoderImpl::Features(const Tensor& x) {
  Tensor f;
  if (!cnn) {
    f = script->forward({x}).toTensor().detach();
  } else if (frozen) {
    torch::NoGradGuard ng;  // no graph through the frozen CNN: its backward is most of a step's cost
    f = cnn->forward(x);
  } else {
    f = cnn->forward(x);
  }
  return torch::adaptive_avg_pool2d(f, {4, 4}).flatten(2);
}

Tensor VisualEncoderImpl::WithSpatial(const Tensor& f) {
  Tensor s = spatial->weight.t().unsqueeze(0).expand({f.size(0), -1, -1});
  return torch::cat({f, s}, 1);
}

NetImpl::NetImpl(const PolicyConfig& c, const Tensor& glove) : cfg(c), cma(c.model == "cma") {
  const int th2 = 2 * c.text_hidden;
  if (glove.defined())
    embed = register_module(
        "embed", nn::Embedding::from_pretrained(
                     glove, nn::EmbeddingFromPretrainedOptions().freeze(c.freeze_embeddings).padding_idx(0)));
  else
    embed = register_module("embed", nn::Embedding(nn::EmbeddingOptions(c.vocab_size, c.embed_dim).padding_idx(0)));
  lstm = register_module("lstm",
                         nn::LSTM(nn::LSTMOptions(c.embed_dim, c.text_hidden).bidirectional(true).batch_first(true)));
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
    compress =
        register_module("compress", nn::Linear(c.hidden + th2 + c.rgb_out + c.depth_out + c.action_embed, c.hidden));
    gru2 = register_module("gru2", nn::GRUCell(c.hidden, c.hidden));
  }
  action_head = register_module("action_head", nn::Linear(c.hidden, kNumActions));
  progress_head = register_module("progress_head", nn::Linear(c.hidden, 1));
  torch::NoGradGuard ng;
  nn::init::orthogonal_(action_head->weight, 0.01);
  nn::init::zeros_(action_head->bias);
  if (c.rnn_orthogonal_init)
    for (auto* gru : {&gru1, &gru2}) {
      if (!*gru) continue;
      for (auto& p : (*gru)->named_parameters()) {
        if (p.key().find("weight") != std::string::npos)
          nn::init::orthogonal_(p.value());
        else
          nn::init::zeros_(p.value());
      }
    }
}

Instruction NetImpl::EncodeInstruction(const Tensor& tokens) {
  Tensor lengths = (tokens != 0).sum(1).clamp_min(1);
  const int64_t L = lengths.max().item<int64_t>();
  Tensor t = tokens.narrow(1, 0, L);
  // The lengths of a packed sequence live on the CPU (a no-op there), the data on the device.
  auto packed = nn::utils::rnn::pack_padded_sequence(embed->forward(t), lengths.to(torch::kCPU), /*batch_first=*/true,
                                                     /*enforce_sorted=*/false);
  auto out = lstm->forward_with_packed_input(packed);
  Tensor seq = std::get<0>(nn::utils::rnn::pad_packed_sequence(std::get<0>(out), true, 0.0, L));
  Tensor hn = std::get<0>(std::get<1>(out));  // [2, B, h]
  Instruction ins;
  ins.seq = seq.permute({0, 2, 1}).contiguous();
  ins.mask = torch::arange(L, lengths.options()).unsqueeze(0) >= lengths.unsqueeze(1);
  ins.final = torch::cat({hn[0], hn[1]}, 1);
  if (cma) ins.key = text_k->forward(ins.seq);
  return ins;
}

Tensor NetImpl::RgbInput(const Tensor& rgb_nhwc) { return rgb_nhwc.permute({0, 3, 1, 2}).to(torch::kFloat).div(255.0); }

NetOut NetImpl::Forward(const Tensor& depth_sp, const Tensor& rgb_sp, const Tensor& prev_idx, const Tensor& h1,
                        const Tensor& h2, const Instruction& ins) {
  const int64_t T = depth_sp.size(0), B = depth_sp.size(1);
  Tensor depth_in = torch::relu(depth_linear->forward(depth_sp.flatten(2)));  // [T, B, depth_out]
  Tensor rgb_in = torch::relu(rgb_linear->forward(rgb_sp.mean(3)));           // [T, B, rgb_out]
  Tensor pa = action_embed->forward(prev_idx);                                // [T, B, action_embed]
  NetOut o;
  if (!cma) {
    Tensor in = torch::cat({ins.final.unsqueeze(0).expand({T, -1, -1}), rgb_in, depth_in, pa}, 2);
    Tensor s1 = RunGru(gru1, in, h1);
    o.h1 = s1[T - 1];
    o.h2 = h2;
    o.logits = action_head->forward(s1);
    o.progress = torch::tanh(progress_head->forward(s1)).squeeze(2);
    return o;
  }
  Tensor s1 = RunGru(gru1, torch::cat({rgb_in, depth_in, pa}, 2), h1);               // [T, B, hidden]
  Tensor text = AttendPerEpisode(state_q->forward(s1), ins.key, ins.seq, ins.mask);  // [T, B, 2 text_hidden]
  // Visual attention per frame, over all T x B frames at once.
  auto rkv = rgb_kv->forward(rgb_sp.flatten(0, 1)).split_with_sizes({cfg.hidden / 2, cfg.rgb_out}, 1);
  auto dkv = depth_kv->forward(depth_sp.flatten(0, 1)).split_with_sizes({cfg.hidden / 2, cfg.depth_out}, 1);
  Tensor tq = text_q->forward(text).flatten(0, 1);
  Tensor rgb_att = AttendPerFrame(tq, rkv[0], rkv[1]).view({T, B, -1});
  Tensor depth_att = AttendPerFrame(tq, dkv[0], dkv[1]).view({T, B, -1});
  Tensor x = torch::relu(compress->forward(torch::cat({s1, text, rgb_att, depth_att, pa}, 2)));
  Tensor s2 = RunGru(gru2, x, h2);
  o.h1 = s1[T - 1];
  o.h2 = s2[T - 1];
  o.logits = action_head->forward(s2);
  o.progress = torch::tanh(progress_head->forward(s2)).squeeze(2);
  return o;
}

namespace {

Tensor Param(const nn::Module& m, const std::string& name) {
  const auto params = m.named_parameters(/*recurse=*/false);
  const Tensor* t = params.find(name);
  if (!t) throw std::invalid_argument("no parameter '" + name + "'");
  return *t;
}

// A 1x1 Conv1d's weights as a Linear's: [out, in, 1] -> [out, in].
Tensor Matrix(const nn::Conv1d& c) { return c->weight.squeeze(2); }

// Attention of one query per frame over that frame's 16 cells, by way of the
// cells' features x [rows, C, 16] instead of the keys and values the 1x1
// convolution `kv` makes of them: q . (W_k x_l + b_k) = (W_k^T q) . x_l + q . b_k,
// and the second term is the same for every cell (the softmax drops it); the
// weights sum to 1, so sum_l w_l (W_v x_l + b_v) = W_v (sum_l w_l x_l) + b_v.
Tensor AttendCells(const Tensor& q, const nn::Conv1d& kv, const Tensor& x, int64_t keys) {
  const Tensor w = Matrix(kv);
  const Tensor qx = q.mm(w.narrow(0, 0, keys));  // [rows, C]
  const Tensor weights = torch::softmax((qx.unsqueeze(2) * x).sum(1) / std::sqrt(static_cast<double>(keys)), 1);
  const Tensor pooled = (weights.unsqueeze(1) * x).sum(2);  // [rows, C]
  const int64_t values = w.size(0) - keys;
  return torch::addmm(kv->bias.narrow(0, keys, values), pooled, w.narrow(0, keys, values).t());
}

// A GRUCell's layer over packed episodes from zero states.
Tensor GruLayer(const nn::GRUCell& cell, const Tensor& x, const Packing& p) {
  const Tensor gi = torch::addmm(cell->bias_ih, x, cell->weight_ih.t());
  return GruRecurrence(gi, torch::zeros({p.episodes(), cell->weight_hh.size(1)}), cell->weight_hh, cell->bias_hh, p);
}

}  // namespace

NetImpl::PackedOut NetImpl::ForwardPacked(const Tensor& depth_sp, const Tensor& rgb_sp, const Tensor& prev_idx,
                                          const Packing& frames, const Tensor& tokens) {
  // The instruction: each episode's first max(1, nonzero tokens) tokens, as EncodeInstruction.
  const int64_t B = frames.episodes();
  std::vector<int64_t> lengths(B);
  const Tensor tok = tokens.contiguous();
  for (int64_t b = 0; b < B; ++b) {
    const int64_t* row = tok.data_ptr<int64_t>() + b * tok.size(1);
    lengths[b] = std::max<int64_t>(1, std::count_if(row, row + tok.size(1), [](int64_t v) { return v != 0; }));
  }
  const Packing words(lengths);
  Tensor ids = torch::empty({words.rows}, torch::kLong);
  for (int64_t b = 0; b < B; ++b)
    std::copy_n(tok.data_ptr<int64_t>() + b * tok.size(1), lengths[b], ids.data_ptr<int64_t>() + words.start[b]);
  const Tensor e = embed->forward(ids);  // [words, embed]
  auto direction = [&](const std::string& suffix, bool reverse) {
    const Tensor gi = torch::addmm(Param(*lstm, "bias_ih_l0" + suffix), e, Param(*lstm, "weight_ih_l0" + suffix).t());
    return LstmRecurrence(gi, Param(*lstm, "weight_hh_l0" + suffix), Param(*lstm, "bias_hh_l0" + suffix), words,
                          reverse);
  };
  const Tensor forward = direction("", false), backward = direction("_reverse", true);
  const Tensor seq = torch::cat({forward, backward}, 1);  // [words, 2 text_hidden]

  Tensor depth_in = torch::relu(depth_linear->forward(depth_sp.flatten(1)));  // [rows, depth_out]
  Tensor rgb_in = torch::relu(rgb_linear->forward(rgb_sp.mean(2)));           // [rows, rgb_out]
  Tensor pa = action_embed->forward(prev_idx);                                // [rows, action_embed]
  PackedOut o;
  if (!cma) {
    std::vector<int64_t> last(B), first(B);
    for (int64_t b = 0; b < B; ++b) {
      first[b] = words.start[b];
      last[b] = words.start[b] + words.length[b] - 1;
    }
    // The BiLSTM's final states: the forward direction's at the last word, the backward's at the first.
    const Tensor final =
        torch::cat({forward.index_select(0, torch::tensor(last)), backward.index_select(0, torch::tensor(first))}, 1);
    Tensor s1 =
        GruLayer(gru1, torch::cat({final.index_select(0, frames.EpisodeOfRow()), rgb_in, depth_in, pa}, 1), frames);
    o.logits = action_head->forward(s1);
    o.progress = torch::tanh(progress_head->forward(s1)).squeeze(1);
    return o;
  }
  const Tensor key = torch::addmm(text_k->bias, seq, Matrix(text_k).t());  // [words, 2 text_hidden]
  Tensor s1 = GruLayer(gru1, torch::cat({rgb_in, depth_in, pa}, 1), frames);
  Tensor text = EpisodeAttention(state_q->forward(s1), key, seq, frames, words);
  Tensor tq = text_q->forward(text);
  Tensor rgb_att = AttendCells(tq, rgb_kv, rgb_sp, cfg.hidden / 2);
  Tensor depth_att = AttendCells(tq, depth_kv, depth_sp, cfg.hidden / 2);
  Tensor x = torch::relu(compress->forward(torch::cat({s1, text, rgb_att, depth_att, pa}, 1)));
  Tensor s2 = GruLayer(gru2, x, frames);
  o.logits = action_head->forward(s2);
  o.progress = torch::tanh(progress_head->forward(s2)).squeeze(1);
  return o;
}

void NetImpl::MoveTo(torch::Device device) {
  to(device);
  for (VisualEncoder* enc : {&depth_enc, &rgb_enc})
    if ((*enc)->script) (*enc)->script->to(device);
}

std::string ArchiveToCpu(const std::string& archive_bytes) {
  std::istringstream in(archive_bytes);
  torch::jit::Module module = torch::jit::load(in, torch::kCPU);
  std::ostringstream out;
  module.save(out);
  return out.str();
}

}  // namespace law::policy
