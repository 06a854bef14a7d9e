// The policies' torch modules: CMA (VLN-CE's CMAPolicy) and the Seq2Seq baseline.
// Internal to common/policy: this header includes torch, so nothing outside this
// module includes it but its tests (through the test-only target law_policy_testing).
//
// One forward pass serves training and acting: Net::Forward runs T steps for B
// episodes. Training calls it once with whole padded episodes (T = the longest), so
// every layer except the two GRU recurrences runs batched over T x B; acting calls
// it with T = 1 and each environment's recurrent state.
#pragma once

#include <torch/script.h>
#include <torch/torch.h>

#include <memory>
#include <string>

#include "common/policy/fused.h"
#include "common/policy/policy.h"

namespace law::policy {

// Small CNN trained end to end: [N, in, S, S] -> [N, out, 4, 4].
struct CnnEncoderImpl : torch::nn::Module {
  torch::nn::Sequential net;
  CnnEncoderImpl(int in, int out);
  torch::Tensor forward(const torch::Tensor& x) { return net->forward(x); }
};
TORCH_MODULE(CnnEncoder);

// A visual encoder: the CNN, or a frozen TorchScript module loaded by path.
struct VisualEncoderImpl : torch::nn::Module {
  CnnEncoder cnn{nullptr};
  bool frozen = false;  // the CNN is not trained: it runs without gradients
  std::shared_ptr<torch::jit::script::Module> script;
  torch::nn::Embedding spatial{nullptr};  // one learned vector per 4x4 cell
  VisualEncoderImpl(int in, int out, int spatial_dim, const std::string& script_path);
  // Not trained: a frozen CNN or a TorchScript module.
  bool fixed() const { return !cnn || frozen; }
  // [N, in, S, S] -> [N, out + spatial, 16]: WithSpatial(Features(x)).
  torch::Tensor forward(const torch::Tensor& x) { return WithSpatial(Features(x)); }
  // The CNN's (or module's) pooled features: [N, in, S, S] -> [N, out, 16].
  torch::Tensor Features(const torch::Tensor& x);
  // The learned cell embeddings appended: [N, out, 16] -> [N, out + spatial, 16].
  torch::Tensor WithSpatial(const torch::Tensor& f);
};
TORCH_MODULE(VisualEncoder);

// Pretrained encoders (encoder_pretrain.h): loads the bytes PretrainEncoders
// wrote into `depth` and `rgb`; an error names what does not match.
core::Status LoadEncoders(const std::string& bytes, const PolicyConfig& config, CnnEncoder& depth, CnnEncoder& rgb);

struct Instruction {
  torch::Tensor seq;    // [B, 2h, L]
  torch::Tensor mask;   // [B, L] true at padding
  torch::Tensor final;  // [B, 2h] final states (seq2seq)
  torch::Tensor key;    // [B, 2h, L] text keys (cma)
};

struct NetOut {
  torch::Tensor logits;    // [T, B, kNumActions]
  torch::Tensor progress;  // [T, B]
  torch::Tensor h1, h2;    // [B, hidden]: the recurrent states after step T-1
};

// CMA and Seq2Seq share encoders and heads; Forward differs.
struct NetImpl : torch::nn::Module {
  PolicyConfig cfg;
  bool cma;
  torch::nn::Embedding embed{nullptr};
  torch::nn::LSTM lstm{nullptr};
  VisualEncoder depth_enc{nullptr}, rgb_enc{nullptr};
  torch::nn::Linear depth_linear{nullptr}, rgb_linear{nullptr};
  torch::nn::Embedding action_embed{nullptr};
  // GRUCell modules hold the recurrent weights (their names are part of the weights
  // bytes); Forward runs them over a whole sequence with the fused torch::gru.
  torch::nn::GRUCell gru1{nullptr}, gru2{nullptr};
  torch::nn::Linear state_q{nullptr}, text_q{nullptr}, compress{nullptr};
  torch::nn::Conv1d text_k{nullptr}, rgb_kv{nullptr}, depth_kv{nullptr};
  torch::nn::Linear action_head{nullptr}, progress_head{nullptr};

  // `glove` [vocab, embed_dim] or undefined (learned embeddings).
  NetImpl(const PolicyConfig& c, const torch::Tensor& glove);

  Instruction EncodeInstruction(const torch::Tensor& tokens);  // [B, L] long, 0 = padding
  // Spatial features of N frames: depth [N, 1, D, D] float in [0, 1] -> [N, Cd + S, 16];
  // RGB [N, R, R, 3] uint8 (as stored) -> [N, Cr + S, 16].
  torch::Tensor EncodeDepth(const torch::Tensor& depth) { return depth_enc->forward(depth); }
  torch::Tensor EncodeRgb(const torch::Tensor& rgb_nhwc) { return rgb_enc->forward(RgbInput(rgb_nhwc)); }
  // RGB as the encoder takes it: [N, R, R, 3] uint8 -> [N, 3, R, R] float in [0, 1].
  static torch::Tensor RgbInput(const torch::Tensor& rgb_nhwc);

  // T steps of B episodes: depth_sp / rgb_sp [T, B, C, 16], prev_idx [T, B] long
  // (previous action + 1, 0 = none), h1 / h2 [B, hidden] the states before step 0.
  // Steps of an episode depend only on its earlier steps, so padding at the end of
  // shorter episodes does not change their valid outputs.
  NetOut Forward(const torch::Tensor& depth_sp, const torch::Tensor& rgb_sp, const torch::Tensor& prev_idx,
                 const torch::Tensor& h1, const torch::Tensor& h2, const Instruction& ins);

  // Training's forward pass on the fused kernels (fused.h; CPU, float): the B
  // episodes of `frames` packed one after another, depth_sp / rgb_sp [rows, C, 16]
  // and prev_idx [rows] long, their instructions tokens [B, L] (0 = padding).
  // The same function of the weights as EncodeInstruction then Forward from zero
  // states, computed on the episodes' steps and tokens only (no padding).
  struct PackedOut {
    torch::Tensor logits;    // [rows, kNumActions]
    torch::Tensor progress;  // [rows]
  };
  PackedOut ForwardPacked(const torch::Tensor& depth_sp, const torch::Tensor& rgb_sp, const torch::Tensor& prev_idx,
                          const Packing& frames, const torch::Tensor& tokens);

  // Module::to plus the TorchScript encoders, which are not registered submodules.
  void MoveTo(torch::Device device);
};
TORCH_MODULE(Net);

// The fixed encoders' features of one episode's frames (Policy::EncodeFixed),
// before the learned cell embeddings: depth [steps, Cd, 16], rgb [steps, Cr, 16],
// on the policy's device, made from the encoder weights of `generation`.
struct FixedFeatures {
  torch::Tensor depth, rgb;
  uint64_t generation = 0;
};

// A serialize::OutputArchive's bytes with every tensor on the CPU (through the
// TorchScript loader, which places the tensors on the device it is given): what a
// non-CPU policy exports, so its weights and optimizer state load on CPU-only machines.
std::string ArchiveToCpu(const std::string& archive_bytes);

}  // namespace law::policy
