// The fused training kernels (common/policy/fused.h) against LibTorch's own
// modules: every output and every gradient, on random inputs, per kernel and for
// the whole network (NetImpl::ForwardPacked against NetImpl::Forward over padded
// batches); then the policy's TrainStep on the two kernels, step by step.
#include "common/policy/fused.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "common/policy/networks.h"
#include "common/policy/perf.h"
#include "tests/testing/policy_fixtures.h"

namespace law::policy {
namespace {

using torch::Tensor;

// Close to 1e-5 of the larger magnitude: float32 in both, summed in other orders.
void ExpectClose(const Tensor& a, const Tensor& b, const std::string& what, double tol = 1e-5) {
  ASSERT_EQ(a.sizes(), b.sizes()) << what;
  const double scale = std::max(1.0, b.abs().max().item<double>());
  const double err = (a - b).abs().max().item<double>();
  EXPECT_LE(err, tol * scale) << what << ": max |difference| " << err << " at scale " << scale;
}

// A fixed random weighting of an output: a loss whose gradient reaches every element.
Tensor Weighted(const Tensor& out, uint64_t seed) {
  torch::manual_seed(seed);
  return (out * torch::randn(out.sizes())).sum();
}

TEST(Packing, StartsOrderAndRunningEpisodesPerStep) {
  const Packing p({2, 4, 1, 4});
  EXPECT_EQ(p.start, (std::vector<int64_t>{0, 2, 6, 7}));
  EXPECT_EQ(p.rows, 11);
  EXPECT_EQ(p.longest, 4);
  EXPECT_EQ(p.order, (std::vector<int64_t>{1, 3, 0, 2}));  // longest first, ties by index
  EXPECT_EQ(p.active, (std::vector<int64_t>{4, 3, 2, 2}));
  const Tensor e = p.EpisodeOfRow();
  EXPECT_TRUE(torch::equal(e, torch::tensor({0, 0, 1, 1, 1, 1, 2, 3, 3, 3, 3}, torch::kLong)));
  EXPECT_THROW(Packing({3, 0}), std::invalid_argument);
}

TEST(FusedGru, MatchesGruCellStepsInOutputsAndGradients) {
  torch::manual_seed(3);
  const int64_t I = 7, H = 12;
  torch::nn::GRUCell cell(I, H);
  const Packing p({5, 1, 3, 5});
  Tensor x = torch::randn({p.rows, I}, torch::requires_grad());
  Tensor h0 = torch::randn({p.episodes(), H}, torch::requires_grad());
  // Fused.
  Tensor gi = torch::addmm(cell->bias_ih, x, cell->weight_ih.t());
  Tensor fused = GruRecurrence(gi, h0, cell->weight_hh, cell->bias_hh, p);
  Weighted(fused, 9).backward();
  std::vector<Tensor> fused_grads = {x.grad().clone(), h0.grad().clone()};
  for (const auto& q : cell->parameters()) fused_grads.push_back(q.grad().clone());
  x.grad().zero_();
  h0.grad().zero_();
  for (auto& q : cell->parameters()) q.grad().zero_();
  // Each episode through GRUCell::forward, a step at a time.
  std::vector<Tensor> rows(p.rows);
  for (int64_t b = 0; b < p.episodes(); ++b) {
    Tensor h = h0.narrow(0, b, 1);
    for (int64_t t = 0; t < p.length[b]; ++t) {
      h = cell->forward(x.narrow(0, p.start[b] + t, 1), h);
      rows[p.start[b] + t] = h;
    }
  }
  Tensor reference = torch::cat(rows, 0);
  ExpectClose(fused, reference, "GRU states");
  Weighted(reference, 9).backward();
  std::vector<Tensor> ref_grads = {x.grad(), h0.grad()};
  for (const auto& q : cell->parameters()) ref_grads.push_back(q.grad());
  const char* names[] = {"x", "h0", "weight_ih", "weight_hh", "bias_ih", "bias_hh"};
  for (size_t i = 0; i < ref_grads.size(); ++i) ExpectClose(fused_grads[i], ref_grads[i], names[i]);
}

TEST(FusedLstm, BothDirectionsMatchABidirectionalLstmInOutputsAndGradients) {
  torch::manual_seed(4);
  const int64_t E = 6, H = 9;
  torch::nn::LSTM lstm(torch::nn::LSTMOptions(E, H).bidirectional(true).batch_first(true));
  const Packing p({4, 7, 1});
  Tensor x = torch::randn({p.rows, E}, torch::requires_grad());
  auto params = lstm->named_parameters();
  auto direction = [&](const std::string& s, bool reverse) {
    Tensor gi = torch::addmm(params["bias_ih_l0" + s], x, params["weight_ih_l0" + s].t());
    return LstmRecurrence(gi, params["weight_hh_l0" + s], params["bias_hh_l0" + s], p, reverse);
  };
  Tensor fused = torch::cat({direction("", false), direction("_reverse", true)}, 1);
  Weighted(fused, 5).backward();
  std::vector<Tensor> fused_grads = {x.grad().clone()};
  for (const auto& q : lstm->parameters()) fused_grads.push_back(q.grad().clone());
  x.grad().zero_();
  for (auto& q : lstm->parameters()) q.grad().zero_();
  // Each episode alone through the module.
  std::vector<Tensor> rows;
  for (int64_t b = 0; b < p.episodes(); ++b)
    rows.push_back(std::get<0>(lstm->forward(x.narrow(0, p.start[b], p.length[b]).unsqueeze(0)))[0]);
  Tensor reference = torch::cat(rows, 0);
  ExpectClose(fused, reference, "LSTM states");
  Weighted(reference, 5).backward();
  ExpectClose(fused_grads[0], x.grad(), "x");
  size_t i = 1;
  for (const auto& q : lstm->named_parameters()) ExpectClose(fused_grads[i++], q.value().grad(), q.key());
}

TEST(FusedAttention, MatchesPerEpisodeSoftmaxAttentionInOutputsAndGradients) {
  torch::manual_seed(5);
  const int64_t C = 8, V = 5;
  const Packing pq({3, 6, 1}), pkv({4, 2, 5});
  Tensor q = torch::randn({pq.rows, C}, torch::requires_grad());
  Tensor k = torch::randn({pkv.rows, C}, torch::requires_grad());
  Tensor v = torch::randn({pkv.rows, V}, torch::requires_grad());
  Tensor fused = EpisodeAttention(q, k, v, pq, pkv);
  Weighted(fused, 6).backward();
  const std::vector<Tensor> fused_grads = {q.grad().clone(), k.grad().clone(), v.grad().clone()};
  for (Tensor* t : {&q, &k, &v}) t->grad().zero_();
  std::vector<Tensor> rows;
  for (int64_t b = 0; b < pq.episodes(); ++b) {
    Tensor qb = q.narrow(0, pq.start[b], pq.length[b]), kb = k.narrow(0, pkv.start[b], pkv.length[b]);
    Tensor w = torch::softmax(qb.mm(kb.t()) / std::sqrt(static_cast<double>(C)), 1);
    rows.push_back(w.mm(v.narrow(0, pkv.start[b], pkv.length[b])));
  }
  Tensor reference = torch::cat(rows, 0);
  ExpectClose(fused, reference, "attention");
  Weighted(reference, 6).backward();
  const char* names[] = {"q", "k", "v"};
  for (int i = 0; i < 3; ++i)
    ExpectClose(fused_grads[i], std::vector<Tensor>{q.grad(), k.grad(), v.grad()}[i], names[i]);
}

PolicyConfig Small(const std::string& model) {
  PolicyConfig c = testing::TinyPolicy(model);
  c.hidden = 24;
  c.text_hidden = 10;
  c.depth_channels = 6;
  c.rgb_channels = 10;
  c.depth_out = 8;
  c.rgb_out = 12;
  c.action_embed = 6;
  c.vocab_size = 30;
  return c;
}

class PackedForward : public ::testing::TestWithParam<std::string> {};

// The network's two training paths on the same episodes: the eager modules over
// [T, B] padded at the end of the shorter episodes, the fused kernels over the
// episodes packed; outputs at every valid step and every parameter's gradient
// (the encoders trained, so their gradients pass through both).
TEST_P(PackedForward, MatchesThePaddedForwardInOutputsAndEveryGradient) {
  const PolicyConfig c = Small(GetParam());
  torch::manual_seed(17);
  Net net(c, Tensor());
  net->train();
  {
    torch::NoGradGuard ng;
    net->action_head->weight.normal_(0.0, 1.0);  // logits of order 1
  }
  const std::vector<int64_t> lengths = {5, 2, 7, 1};
  const Packing p(lengths);
  const int64_t B = p.episodes(), T = p.longest, D = c.depth_size, R = c.rgb_size;
  Tensor tokens = torch::randint(1, c.vocab_size, {B, 9}, torch::kLong);
  tokens[1].narrow(0, 4, 5).zero_();
  tokens[3].zero_();  // no words: one padding token, as EncodeInstruction reads it
  Tensor depth = torch::rand({p.rows, 1, D, D});
  Tensor rgb = torch::randint(0, 256, {p.rows, R, R, 3}, torch::kUInt8);
  Tensor prev = torch::randint(0, kNumActions + 1, {p.rows}, torch::kLong);
  Tensor where = torch::empty({p.rows}, torch::kLong);  // packed row -> t * B + b
  for (int64_t b = 0; b < B; ++b)
    for (int64_t t = 0; t < lengths[b]; ++t) where[p.start[b] + t] = t * B + b;

  // Every parameter's gradient by name (zeros where a path leaves one out: the
  // fused attention never forms the visual keys' bias term, whose gradient is 0).
  auto grads = [&] {
    std::map<std::string, Tensor> g;
    for (auto& q : net->named_parameters()) {
      Tensor& grad = q.value().mutable_grad();
      g[q.key()] = grad.defined() ? grad.clone() : torch::zeros_like(q.value());
      if (grad.defined()) grad.zero_();
    }
    return g;
  };
  NetImpl::PackedOut fused = net->ForwardPacked(net->EncodeDepth(depth), net->EncodeRgb(rgb), prev, p, tokens);
  (Weighted(fused.logits, 1) + Weighted(fused.progress, 2)).backward();
  const auto fused_grads = grads();

  auto padded = [&](const Tensor& x) {
    std::vector<int64_t> shape = x.sizes().vec();
    shape[0] = T * B;
    Tensor out = torch::zeros(shape, x.options()).index_copy(0, where, x);
    shape.erase(shape.begin());
    shape.insert(shape.begin(), {T, B});
    return out.view(shape);
  };
  Tensor h0 = torch::zeros({B, c.hidden});
  NetOut eager = net->Forward(padded(net->EncodeDepth(depth)), padded(net->EncodeRgb(rgb)), padded(prev), h0, h0,
                              net->EncodeInstruction(tokens));
  Tensor logits = eager.logits.flatten(0, 1).index_select(0, where);
  Tensor progress = eager.progress.flatten(0, 1).index_select(0, where);
  ExpectClose(fused.logits, logits, GetParam() + " logits");
  ExpectClose(fused.progress, progress, GetParam() + " progress");
  (Weighted(logits, 1) + Weighted(progress, 2)).backward();
  const auto eager_grads = grads();
  for (const auto& [name, g] : eager_grads) ExpectClose(fused_grads.at(name), g, GetParam() + " gradient of " + name);
}

INSTANTIATE_TEST_SUITE_P(Models, PackedForward, ::testing::Values("cma", "seq2seq"));

// Episodes of the given lengths with random frames and labels, some with second labels.
std::vector<EpisodeData> RandomEpisodes(const PolicyConfig& c, const std::vector<int>& lengths, uint64_t seed) {
  torch::manual_seed(seed);
  std::vector<EpisodeData> out;
  for (size_t i = 0; i < lengths.size(); ++i) {
    EpisodeData e;
    const int n = lengths[i];
    e.steps = n;
    Tensor tok = torch::randint(1, c.vocab_size, {6 + static_cast<int64_t>(i)}, torch::kLong);
    for (int64_t k = 0; k < tok.size(0); ++k) e.tokens.push_back(static_cast<int>(tok[k].item<int64_t>()));
    e.tokens.push_back(0);
    Tensor d = torch::randint(0, 65536, {n * c.depth_size * c.depth_size}, torch::kInt);
    Tensor r = torch::randint(0, 256, {n * c.rgb_size * c.rgb_size * 3}, torch::kInt);
    for (int64_t k = 0; k < d.size(0); ++k) e.depth.push_back(static_cast<uint16_t>(d[k].item<int>()));
    for (int64_t k = 0; k < r.size(0); ++k) e.rgb.push_back(static_cast<uint8_t>(r[k].item<int>()));
    Tensor a = torch::randint(0, kNumActions, {n}, torch::kLong);
    for (int t = 0; t < n; ++t) {
      e.oracle_action.push_back(static_cast<int>(a[t].item<int64_t>()));
      e.prev_action.push_back(t == 0 ? -1 : e.oracle_action[t - 1]);
      e.progress.push_back(static_cast<float>(t) / n);
      if (i % 2) e.oracle_action_2.push_back((e.oracle_action[t] + 1) % kNumActions);
    }
    out.push_back(std::move(e));
  }
  return out;
}

// TrainStep on the fused kernels and on the eager modules, from the same weights,
// on the same batches: the loss, its terms, the accuracy and the gradient norm of
// every step agree while the two policies' weights evolve apart only by rounding.
// With several compute threads the fused path splits each batch into as many
// parts, each on its own thread: their losses and gradients add up to the batch's.
class FusedTraining : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override {
    before_ = ComputeThreads();
    SetComputeThreads(GetParam());
  }
  void TearDown() override { SetComputeThreads(before_); }
  int before_ = 1;
};

TEST_P(FusedTraining, TrainsStepForStepAsTheEagerPath) {
  PolicyConfig c = testing::TinyPolicy();
  std::vector<std::unique_ptr<Policy>> policies;
  for (TrainKernels k : {TrainKernels::kFused, TrainKernels::kEager}) {
    policies.push_back(std::move(Policy::Create(c, 7)).value());
    policies.back()->SetTrainKernels(k);
    policies.back()->SetLearningRate(1e-3);
    EXPECT_EQ(policies.back()->train_kernels(), k);
  }
  const auto episodes = RandomEpisodes(c, {9, 3, 14, 1, 6, 11}, 8);
  const LossParams lp{3.2f, 1.0f, 2.0f};
  for (int step = 0; step < 20; ++step) {
    std::vector<const EpisodeData*> batch;
    for (size_t i = 0; i < 4; ++i) batch.push_back(&episodes[(step + i * (step % 3 + 1)) % episodes.size()]);
    auto fused = policies[0]->TrainStep(batch, lp);
    auto eager = policies[1]->TrainStep(batch, lp);
    ASSERT_TRUE(fused.ok()) << fused.status().ToString();
    ASSERT_TRUE(eager.ok()) << eager.status().ToString();
    EXPECT_NEAR(fused->loss, eager->loss, 1e-4 * std::max(1.0, eager->loss)) << "step " << step;
    EXPECT_NEAR(fused->action_loss, eager->action_loss, 1e-4) << "step " << step;
    EXPECT_NEAR(fused->progress_loss, eager->progress_loss, 1e-4) << "step " << step;
    EXPECT_NEAR(fused->accuracy, eager->accuracy, 1e-9) << "step " << step;
    EXPECT_NEAR(fused->grad_norm, eager->grad_norm, 1e-3 * eager->grad_norm) << "step " << step;
    EXPECT_EQ(fused->steps, eager->steps);
  }
  auto a = *WeightTensors(policies[0]->ExportWeights()), b = *WeightTensors(policies[1]->ExportWeights());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].second.size(), b[i].second.size()) << a[i].first;
    double err = 0;
    for (size_t k = 0; k < a[i].second.size(); ++k)
      err = std::max<double>(err, std::abs(a[i].second[k] - b[i].second[k]));
    EXPECT_LT(err, 1e-4) << a[i].first;
  }
  EXPECT_EQ(ComputeThreads(), GetParam());  // a step leaves the threads as it found them
}

// The same steps twice give the same weights, byte for byte: the parts' gradients
// are added in part order, whichever thread finishes first. (The optimizer's bytes
// name its state by tensor address, so they differ between two policies.)
TEST_P(FusedTraining, IsDeterministic) {
  PolicyConfig c = testing::TinyPolicy();
  const auto episodes = RandomEpisodes(c, {9, 3, 14, 1, 6, 11}, 8);
  std::vector<const EpisodeData*> batch;
  for (const auto& e : episodes) batch.push_back(&e);
  std::string weights[2];
  for (std::string& w : weights) {
    auto p = std::move(Policy::Create(c, 7)).value();
    for (int step = 0; step < 5; ++step) ASSERT_TRUE(p->TrainStep(batch, {}).ok());
    w = p->ExportWeights();
  }
  EXPECT_TRUE(weights[0] == weights[1]);
}

INSTANTIATE_TEST_SUITE_P(ComputeThreads, FusedTraining, ::testing::Values(1, 2, 3));

// The profiler sees both kernels: the fused path dispatches fewer operators and
// its FLOPs (counted from the BLAS calls) are no more than the padded path's.
TEST(OpProfiler, CountsPhasesOperatorsAndFlopsOfBothKernels) {
  PolicyConfig c = testing::TinyPolicy();
  const auto episodes = RandomEpisodes(c, {12, 3, 7}, 9);
  std::vector<const EpisodeData*> batch;
  for (const auto& e : episodes) batch.push_back(&e);
  OpProfile seen[2];
  int k = 0;
  for (TrainKernels kernels : {TrainKernels::kFused, TrainKernels::kEager}) {
    auto p = std::move(Policy::Create(c, 7)).value();
    p->SetTrainKernels(kernels);
    OpProfiler profiler;
    ASSERT_TRUE(p->TrainStep(batch, {}).ok());
    ASSERT_TRUE(p->TrainStep(batch, {}).ok());
    seen[k++] = profiler.Read();
  }
  for (const OpProfile& s : seen) {
    EXPECT_EQ(s.steps, 2);
    EXPECT_GT(s.forward.ops, 0);
    EXPECT_GT(s.backward.ops, 0);
    EXPECT_GT(s.optimizer.ops, 0);
    EXPECT_GE(s.forward.dispatched, s.forward.ops);
    EXPECT_GT(s.forward.flops, 0);
    EXPECT_GT(s.backward.flops, s.forward.flops);  // the input and the weight gradients
    ASSERT_FALSE(s.ops.empty());
    for (size_t i = 1; i < s.ops.size(); ++i) EXPECT_GE(s.ops[i - 1].seconds, s.ops[i].seconds);
  }
  EXPECT_LT(seen[0].forward.ops + seen[0].backward.ops, seen[1].forward.ops + seen[1].backward.ops);
  EXPECT_LT(seen[0].flops(), seen[1].flops());  // 22 steps computed, against 3 x 12 padded
}

}  // namespace
}  // namespace law::policy
