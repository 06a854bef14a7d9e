// The sequence-level forward (training) against a step-by-step loop written with
// the modules' own per-step calls (GRUCell::forward, one attention per step).
#include "common/policy/networks.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

namespace law::policy {
namespace {

using torch::Tensor;

PolicyConfig Small(const std::string& model) {
  PolicyConfig c;
  c.model = model;
  c.hidden = 24;
  c.text_hidden = 10;
  c.depth_size = c.rgb_size = 16;
  c.depth_channels = 6;
  c.rgb_channels = 10;
  c.spatial_embed = 4;
  c.depth_out = 8;
  c.rgb_out = 12;
  c.action_embed = 6;
  c.vocab_size = 30;
  c.embed_dim = 8;
  return c;
}

// q [N, C], k [N, C, L], v [N, V, L] -> [N, V].
Tensor Attend(const Tensor& q, const Tensor& k, const Tensor& v, const Tensor& mask = {}) {
  Tensor logits = torch::einsum("nc,nci->ni", {q, k});
  if (mask.defined()) logits = logits - mask.to(torch::kFloat) * 1e8;
  return torch::einsum("ni,nci->nc", {torch::softmax(logits / std::sqrt(static_cast<double>(k.size(1))), 1), v});
}

// One step of B episodes: sp [B, C, 16], prev [B]; updates h1, h2; returns logits [B, A] and progress [B].
std::pair<Tensor, Tensor> ReferenceStep(Net& net, const Tensor& depth_sp, const Tensor& rgb_sp, const Tensor& prev,
                                        Tensor& h1, Tensor& h2, const Instruction& ins) {
  const PolicyConfig& c = net->cfg;
  Tensor depth_in = torch::relu(net->depth_linear->forward(depth_sp.flatten(1)));
  Tensor rgb_in = torch::relu(net->rgb_linear->forward(rgb_sp.mean(2)));
  Tensor pa = net->action_embed->forward(prev);
  if (!net->cma) {
    h1 = net->gru1->forward(torch::cat({ins.final, rgb_in, depth_in, pa}, 1), h1);
    return {net->action_head->forward(h1), torch::tanh(net->progress_head->forward(h1)).squeeze(1)};
  }
  h1 = net->gru1->forward(torch::cat({rgb_in, depth_in, pa}, 1), h1);
  Tensor text = Attend(net->state_q->forward(h1), ins.key, ins.seq, ins.mask);
  auto rkv = net->rgb_kv->forward(rgb_sp).split_with_sizes({c.hidden / 2, c.rgb_out}, 1);
  auto dkv = net->depth_kv->forward(depth_sp).split_with_sizes({c.hidden / 2, c.depth_out}, 1);
  Tensor tq = net->text_q->forward(text);
  Tensor x = torch::relu(
      net->compress->forward(torch::cat({h1, text, Attend(tq, rkv[0], rkv[1]), Attend(tq, dkv[0], dkv[1]), pa}, 1)));
  h2 = net->gru2->forward(x, h2);
  return {net->action_head->forward(h2), torch::tanh(net->progress_head->forward(h2)).squeeze(1)};
}

class SequenceForward : public ::testing::TestWithParam<std::string> {};

TEST_P(SequenceForward, MatchesTheStepLoop) {
  const PolicyConfig c = Small(GetParam());
  torch::manual_seed(17);
  Net net(c, Tensor());
  net->train();  // the training path; nothing in the net behaves differently in eval
  {
    // Logits of order 1 (the action head's initial gain is 0.01), so the tolerance means something.
    torch::NoGradGuard ng;
    net->action_head->weight.normal_(0.0, 1.0);
  }
  const std::vector<int64_t> lengths = {5, 3, 1};
  const int64_t B = static_cast<int64_t>(lengths.size()), T = 5, D = c.depth_size, R = c.rgb_size;
  // Instructions of different lengths (0 = padding); observations everywhere, padding too.
  Tensor tokens = torch::randint(1, c.vocab_size, {B, 7}, torch::kLong);
  tokens[1].narrow(0, 4, 3).zero_();
  tokens[2].narrow(0, 2, 5).zero_();
  Tensor depth = torch::rand({T * B, 1, D, D});
  Tensor rgb = torch::randint(0, 256, {T * B, R, R, 3}, torch::kUInt8);
  Tensor prev = torch::randint(0, kNumActions + 1, {T, B}, torch::kLong);

  Tensor depth_sp = net->EncodeDepth(depth).view({T, B, -1, 16});
  Tensor rgb_sp = net->EncodeRgb(rgb).view({T, B, -1, 16});
  Tensor h0 = torch::zeros({B, c.hidden});
  NetOut seq = net->Forward(depth_sp, rgb_sp, prev, h0, h0, net->EncodeInstruction(tokens));
  ASSERT_EQ(seq.logits.sizes(), (std::vector<int64_t>{T, B, kNumActions}));
  ASSERT_EQ(seq.progress.sizes(), (std::vector<int64_t>{T, B}));

  // Each episode alone, one step at a time, over its valid steps only.
  for (int64_t b = 0; b < B; ++b) {
    Instruction ins = net->EncodeInstruction(tokens.narrow(0, b, 1));
    Tensor h1 = torch::zeros({1, c.hidden}), h2 = torch::zeros({1, c.hidden});
    for (int64_t t = 0; t < lengths[b]; ++t) {
      auto [logits, progress] = ReferenceStep(net, depth_sp[t].narrow(0, b, 1), rgb_sp[t].narrow(0, b, 1),
                                              prev[t].narrow(0, b, 1), h1, h2, ins);
      EXPECT_TRUE(torch::allclose(seq.logits[t][b], logits[0], 1e-4, 1e-5))
          << GetParam() << " episode " << b << " step " << t << "\n"
          << seq.logits[t][b] << "\nvs\n"
          << logits[0];
      EXPECT_NEAR(seq.progress[t][b].item<float>(), progress[0].item<float>(), 1e-5);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Models, SequenceForward, ::testing::Values("cma", "seq2seq"));

// What a non-CPU policy exports: an archive's bytes moved to the CPU by the TorchScript
// loader. On the CPU it must stay a loadable archive of the same tensors (weights, and
// the optimizer state with its step counts).
TEST(ArchiveToCpu, KeepsWeightsAndOptimizerState) {
  torch::manual_seed(1);
  Net a(Small("cma"), Tensor());
  torch::manual_seed(2);
  Net b(Small("cma"), Tensor());
  torch::optim::Adam opt_a(a->parameters(), torch::optim::AdamOptions(1e-2));
  torch::optim::Adam opt_b(b->parameters(), torch::optim::AdamOptions(1e-2));
  auto step = [](Net& net, torch::optim::Adam& opt) {
    Tensor loss = torch::zeros({});
    for (auto& p : net->parameters()) loss = loss + p.sin().sum();
    opt.zero_grad();
    loss.backward();
    opt.step();
  };
  auto save = [](const auto& thing) {
    torch::serialize::OutputArchive archive;
    thing.save(archive);
    std::ostringstream s;
    archive.save_to(s);
    return ArchiveToCpu(s.str());
  };
  auto load = [](auto& thing, const std::string& bytes) {
    std::istringstream in(bytes);
    torch::serialize::InputArchive archive;
    archive.load_from(in);
    thing.load(archive);
  };
  auto same = [](Net& x, Net& y) {
    auto px = x->named_parameters(), py = y->named_parameters();
    if (px.size() != py.size()) return false;
    for (const auto& item : px)
      if (!torch::equal(item.value(), py[item.key()])) return false;
    return true;
  };
  for (int i = 0; i < 3; ++i) step(a, opt_a);
  ASSERT_FALSE(same(a, b));
  load(*b, save(*a));
  EXPECT_TRUE(same(a, b));
  // The moments and step counts came along: the next Adam step is the same on both.
  load(opt_b, save(opt_a));
  step(a, opt_a);
  step(b, opt_b);
  EXPECT_TRUE(same(a, b));
}

TEST(Net, OrthogonalRnnInitGivesOrthonormalGruWeightsAndZeroBiases) {
  // habitat's RNNStateEncoder.layer_init (VLN-CE's CMA): every GRU weight matrix
  // orthogonal, every bias 0. Without the option LibTorch's uniform init leaves
  // nonzero biases and weights far from orthonormal.
  PolicyConfig c = Small("cma");
  c.rnn_orthogonal_init = true;
  torch::manual_seed(3);
  Net net(c, Tensor());
  auto gap = [](const Tensor& w) {  // |W^T W - I| (columns: W is [3H, in] with 3H >= in)
    return (torch::mm(w.t(), w) - torch::eye(w.size(1))).abs().max().item<float>();
  };
  for (auto* gru : {&net->gru1, &net->gru2}) {
    EXPECT_LT(gap((*gru)->weight_ih), 1e-4f);
    EXPECT_LT(gap((*gru)->weight_hh), 1e-4f);
    EXPECT_EQ((*gru)->bias_ih.abs().max().item<float>(), 0.0f);
    EXPECT_EQ((*gru)->bias_hh.abs().max().item<float>(), 0.0f);
  }
  c.rnn_orthogonal_init = false;
  Net plain(c, Tensor());
  EXPECT_GT(plain->gru1->bias_ih.abs().max().item<float>(), 0.0f);
  EXPECT_GT(gap(plain->gru1->weight_hh), 0.1f);
}
}  // namespace
}  // namespace law::policy
