#include "common/policy/policy.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/core/fileio.h"
#include "common/core/process.h"
#include "common/core/rng.h"
#include "common/policy/encoder_pretrain.h"
#include "tests/testing/fixtures.h"
#include "tests/testing/policy_fixtures.h"

namespace law::policy {
namespace {

// These tests train, as `law train` does, with the same process tuning
// (common/core/process.h).
class TrainingProcess : public ::testing::Environment {
 public:
  void SetUp() override { core::TuneProcessForPolicy(); }
};
const auto* const kTrainingProcess = ::testing::AddGlobalTestEnvironment(new TrainingProcess);

PolicyConfig Tiny(const std::string& model = "cma") { return testing::TinyPolicy(model); }

TEST(Loss, MatchesAHandComputedTwoStepBatch) {
  // Episode 0: two steps, both labelled 1. Step 0 has uniform logits: CE = ln 4.
  // Step 1: logits (0, ln 3, 0, 0): p(1) = 3 / 6, CE = ln 2. Step 0 is an
  // inflection (weight 3.2), step 1 is not (1): (3.2 ln4 + ln2) / 4.2.
  // Episode 1: one step labelled 0 with logits (ln 2, 0, 0, 0): p = 2/5, CE = ln 2.5.
  // Progress: hats (0.5, 0.5) and (0) against (0, 1) and (0.25): MSE = (0.25 + 0.25 + 0.0625) / 3.
  std::vector<std::vector<std::vector<float>>> logits = {{{0, 0, 0, 0}, {0, std::log(3.0f), 0, 0}},
                                                         {{std::log(2.0f), 0, 0, 0}}};
  std::vector<std::vector<int>> actions = {{1, 1}, {0}};
  std::vector<std::vector<float>> hat = {{0.5f, 0.5f}, {0.0f}}, target = {{0.0f, 1.0f}, {0.25f}};
  const double ep0 = (3.2 * std::log(4.0) + std::log(2.0)) / 4.2, ep1 = std::log(2.5);
  const double expected = (ep0 + ep1) / 2 + 1.0 * (0.25 + 0.25 + 0.0625) / 3;
  EXPECT_NEAR(LossFromLogits(logits, actions, hat, target, {}), expected, 1e-5);
  // Without inflection weighting and progress, the plain mean of per-episode means.
  LossParams plain{1.0f, 0.0f};
  EXPECT_NEAR(LossFromLogits(logits, actions, hat, target, plain), ((std::log(4.0) + std::log(2.0)) / 2 + ep1) / 2,
              1e-5);
}

TEST(Loss, InflectionWeights) {
  EXPECT_EQ(InflectionWeights({1, 1, 2, 2, 0}, 3.2f), (std::vector<float>{3.2f, 1, 3.2f, 1, 3.2f}));
  EXPECT_TRUE(InflectionWeights({}, 3.2f).empty());
}

TEST(Loss, StopWeightScalesOnlyTheStepsLabelledStop) {
  // Labels 1, 1, 0 (STOP), 0: inflections at steps 0 and 2; STOP at 2 and 3.
  EXPECT_EQ(StepWeights({1, 1, 0, 0}, {3.2f, 1.0f, 5.0f}), (std::vector<float>{3.2f, 1, 16.0f, 5.0f}));
  EXPECT_EQ(StepWeights({1, 1, 0, 0}, {}), InflectionWeights({1, 1, 0, 0}, 3.2f));
  // One episode labelled 1 then STOP: step 0 uniform logits (CE ln 4, weight 3.2),
  // step 1 logits (ln 3, 0, 0, 0): p(STOP) = 3 / 6, CE ln 2, weight 3.2 x 5.
  std::vector<std::vector<std::vector<float>>> logits = {{{0, 0, 0, 0}, {std::log(3.0f), 0, 0, 0}}};
  std::vector<std::vector<float>> progress = {{0.0f, 0.0f}};
  const double expected = (3.2 * std::log(4.0) + 16.0 * std::log(2.0)) / 19.2;
  EXPECT_NEAR(LossFromLogits(logits, {{1, 0}}, progress, progress, {3.2f, 0.0f, 5.0f}), expected, 1e-5);
}

TEST(Weights, TheAverageIsTheElementwiseMean) {
  const PolicyConfig cfg = Tiny();
  auto a = Policy::Create(cfg, 1), b = Policy::Create(cfg, 2);
  ASSERT_TRUE(a.ok() && b.ok());
  const std::string wa = (*a)->ExportWeights(), wb = (*b)->ExportWeights();
  auto avg = AverageWeights({wa, wb});
  ASSERT_TRUE(avg.ok()) << avg.status().ToString();
  auto ta = WeightTensors(wa), tb = WeightTensors(wb), tm = WeightTensors(*avg);
  ASSERT_TRUE(ta.ok() && tb.ok() && tm.ok());
  ASSERT_EQ(tm->size(), ta->size());
  size_t differing = 0;
  for (size_t k = 0; k < ta->size(); ++k) {
    const auto& [name, x] = (*ta)[k];
    const auto& y = (*tb)[k].second;
    const auto& m = (*tm)[k].second;
    ASSERT_EQ((*tm)[k].first, name);
    ASSERT_EQ(m.size(), x.size()) << name;
    for (size_t i = 0; i < x.size(); ++i) {
      differing += x[i] != y[i];
      ASSERT_NEAR(m[i], (x[i] + y[i]) / 2, 1e-6 * (1 + std::abs(x[i]) + std::abs(y[i]))) << name << "[" << i << "]";
    }
  }
  EXPECT_GT(differing, 100u);  // two seeds' weights differ, so the mean is not either of them
  // The mean of copies is the weights themselves, bit for bit; it loads as weights.
  auto same = AverageWeights({wa, wa, wa});
  ASSERT_TRUE(same.ok());
  auto ts = WeightTensors(*same);
  ASSERT_TRUE(ts.ok());
  for (size_t k = 0; k < ta->size(); ++k) EXPECT_EQ((*ts)[k].second, (*ta)[k].second) << (*ta)[k].first;
  EXPECT_TRUE((*b)->ImportWeights(*avg).ok());
}

TEST(Weights, AveragingRefusesNothingOtherArchitecturesAndBadBytes) {
  PolicyConfig cfg = Tiny(), wider = Tiny();
  wider.hidden = cfg.hidden * 2;
  auto a = Policy::Create(cfg, 1), w = Policy::Create(wider, 1);
  ASSERT_TRUE(a.ok() && w.ok());
  EXPECT_FALSE(AverageWeights({}).ok());
  auto other = AverageWeights({(*a)->ExportWeights(), (*w)->ExportWeights()});
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.status().message().find("weights 1"), std::string::npos) << other.status().ToString();
  EXPECT_NE(other.status().message().find("hidden"), std::string::npos) << other.status().ToString();
  auto bad = AverageWeights({(*a)->ExportWeights(), "not weights"});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().ToString().find("weights 1"), std::string::npos) << bad.status().ToString();
}

// Random episodes with a learnable rule: the label is a function of the step and the instruction.
std::vector<EpisodeData> ToyEpisodes(const PolicyConfig& c, int n, int steps, uint64_t seed) {
  core::Rng rng(seed);
  std::vector<EpisodeData> out(n);
  for (int e = 0; e < n; ++e) {
    auto& d = out[e];
    d.tokens = {static_cast<int>(rng.UniformInt(2, c.vocab_size - 1)),
                static_cast<int>(rng.UniformInt(2, c.vocab_size - 1)), 0, 0};
    d.steps = steps;
    for (int t = 0; t < steps; ++t) {
      for (int i = 0; i < c.depth_size * c.depth_size; ++i)
        d.depth.push_back(static_cast<uint16_t>(rng.UniformInt(0, 65535)));
      for (int i = 0; i < c.rgb_size * c.rgb_size * 3; ++i)
        d.rgb.push_back(static_cast<uint8_t>(rng.UniformInt(0, 255)));
      int a = t == steps - 1 ? 0 : 1 + (t / 3 + e) % 3;
      d.prev_action.push_back(t == 0 ? -1 : d.oracle_action.back());
      d.oracle_action.push_back(a);
      d.progress.push_back(static_cast<float>(t) / steps);
    }
  }
  return out;
}

TEST(Policy, OverfitsAFewEpisodes) {
  for (const char* model : {"cma", "seq2seq"}) {
    PolicyConfig c = Tiny(model);
    auto p = Policy::Create(c, 3);
    ASSERT_TRUE(p.ok()) << p.status().ToString();
    (*p)->SetLearningRate(3e-3);
    auto eps = ToyEpisodes(c, 4, 12, 7);
    std::vector<const EpisodeData*> batch;
    for (auto& e : eps) batch.push_back(&e);
    auto before = (*p)->Evaluate(batch, {});
    ASSERT_TRUE(before.ok());
    for (int i = 0; i < 300; ++i) ASSERT_TRUE((*p)->TrainStep(batch, {}).ok());
    auto after = (*p)->Evaluate(batch, {});
    ASSERT_TRUE(after.ok());
    EXPECT_GT(after->accuracy, 0.95) << model;
    EXPECT_LT(after->loss, before->loss * 0.3) << model;
    EXPECT_EQ(after->steps, 48);
  }
}

TEST(Policy, PaddingDoesNotChangeAnEpisodesLoss) {
  // The action loss is the mean of per-episode losses: a batch of episodes of different
  // lengths (padded to the longest) gives the mean of each episode's loss alone.
  for (const char* model : {"cma", "seq2seq"}) {
    PolicyConfig c = Tiny(model);
    auto p = std::move(Policy::Create(c, 8)).value();
    auto longer = ToyEpisodes(c, 1, 9, 4), shorter = ToyEpisodes(c, 1, 4, 5);
    auto both = p->Evaluate({&longer[0], &shorter[0]}, {});
    ASSERT_TRUE(both.ok()) << both.status().ToString();
    const double alone = (p->Evaluate({&longer[0]}, {})->action_loss + p->Evaluate({&shorter[0]}, {})->action_loss) / 2;
    EXPECT_NEAR(both->action_loss, alone, 1e-5) << model;
    EXPECT_EQ(both->steps, 13);
  }
}

TEST(Policy, BatchedInferenceMatchesOneEnvAtATime) {
  PolicyConfig c = Tiny();
  auto batched = std::move(Policy::Create(c, 5)).value();
  std::vector<std::unique_ptr<Policy>> solo;
  for (int k = 0; k < 3; ++k) {
    solo.push_back(std::move(Policy::Create(c, 99)).value());
    ASSERT_TRUE(solo.back()->ImportWeights(batched->ExportWeights()).ok());
    solo.back()->ResetStates(1);
  }
  batched->ResetStates(3);
  auto eps = ToyEpisodes(c, 3, 6, 11);
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(batched->StartEpisode(k, eps[k].tokens).ok());
    ASSERT_TRUE(solo[k]->StartEpisode(0, eps[k].tokens).ok());
  }
  std::vector<float> depth(3 * 16 * 16);
  const size_t dn = 16 * 16, rn = 16 * 16 * 3;
  std::vector<int> prev = {-1, -1, -1};
  core::Rng r1(1), r2(1);
  for (int t = 0; t < 6; ++t) {
    std::vector<const float*> d;
    std::vector<const uint8_t*> c3;
    for (int k = 0; k < 3; ++k) {
      for (size_t i = 0; i < dn; ++i) depth[k * dn + i] = eps[k].depth[t * dn + i] / 65535.0f;
      d.push_back(&depth[k * dn]);
      c3.push_back(&eps[k].rgb[t * rn]);
    }
    auto all = batched->Act({0, 1, 2}, d, c3, prev, false, nullptr);
    ASSERT_TRUE(all.ok());
    for (int k = 0; k < 3; ++k) {
      auto one = solo[k]->Act({0}, {d[k]}, {c3[k]}, {prev[k]}, false, nullptr);
      ASSERT_TRUE(one.ok());
      EXPECT_EQ((*all)[k], (*one)[0]) << "step " << t << " env " << k;
    }
    prev = *all;
  }
  // Sampling with the same generator is deterministic.
  std::vector<const float*> d = {&depth[0]};
  std::vector<const uint8_t*> c1 = {&eps[0].rgb[0]};
  EXPECT_EQ(*solo[0]->Act({0}, d, c1, {0}, true, &r1), *solo[1]->Act({0}, d, c1, {0}, true, &r2));
}

TEST(Policy, WeightsRoundTripAndRefuseAnotherArchitecture) {
  PolicyConfig c = Tiny();
  auto a = std::move(Policy::Create(c, 1)).value();
  auto b = std::move(Policy::Create(c, 2)).value();
  auto eps = ToyEpisodes(c, 2, 5, 3);
  std::vector<const EpisodeData*> batch = {&eps[0], &eps[1]};
  double la = a->Evaluate(batch, {})->loss, lb = b->Evaluate(batch, {})->loss;
  EXPECT_NE(la, lb);
  ASSERT_TRUE(b->ImportWeights(a->ExportWeights()).ok());
  EXPECT_DOUBLE_EQ(b->Evaluate(batch, {})->loss, la);
  ASSERT_TRUE(b->ImportOptimizer(a->ExportOptimizer()).ok());

  PolicyConfig wider = c;
  wider.hidden = 64;
  wider.rgb_out = 12;
  auto w = std::move(Policy::Create(wider, 1)).value();
  auto st = w->ImportWeights(a->ExportWeights());
  EXPECT_EQ(st.code(), core::StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("hidden 64 vs 32"), std::string::npos) << st.ToString();
  EXPECT_NE(st.message().find("rgb_out 12 vs 8"), std::string::npos) << st.ToString();
  std::string bytes = a->ExportWeights();
  for (const std::string& cut : {bytes.substr(0, bytes.size() / 2), std::string("garbage")}) {
    auto st_cut = b->ImportWeights(cut);
    EXPECT_EQ(st_cut.code(), core::StatusCode::kCorruption);
    EXPECT_NE(st_cut.message().find("policy weights: "), std::string::npos) << st_cut.ToString();
    EXPECT_NE(st_cut.message().find("truncated"), std::string::npos) << st_cut.ToString();
  }
  // The weights are one core frame: magic LAWW, and a flipped byte is caught by its CRC.
  EXPECT_EQ(bytes.substr(0, 4), "LAWW");
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 1;
  auto damaged = b->ImportWeights(flipped);
  EXPECT_NE(damaged.message().find("policy weights: payload CRC mismatch"), std::string::npos) << damaged.ToString();
  auto opt = b->ImportOptimizer("garbage");
  EXPECT_EQ(opt.code(), core::StatusCode::kCorruption);
  EXPECT_EQ(opt.message().rfind("optimizer state: ", 0), 0u) << opt.ToString();
}

// A copy of another policy's weights is what importing its bytes gives: the
// same bytes out, the same loss; another architecture is refused as the import
// refuses it, naming the fields.
TEST(Policy, CopyingWeightsIsImportingTheirBytes) {
  PolicyConfig c = Tiny();
  auto a = std::move(Policy::Create(c, 1)).value();
  auto b = std::move(Policy::Create(c, 2)).value();
  auto eps = ToyEpisodes(c, 2, 5, 3);
  std::vector<const EpisodeData*> batch = {&eps[0], &eps[1]};
  ASSERT_NE(b->ExportWeights(), a->ExportWeights());
  ASSERT_TRUE(b->CopyWeightsFrom(*a).ok());
  EXPECT_EQ(b->ExportWeights(), a->ExportWeights());
  EXPECT_DOUBLE_EQ(b->Evaluate(batch, {})->loss, a->Evaluate(batch, {})->loss);
  // The copy is of the values, not a view of them: training a leaves b as it was.
  const std::string copied = b->ExportWeights();
  ASSERT_TRUE(a->TrainStep(batch, {}).ok());
  EXPECT_NE(a->ExportWeights(), copied);
  EXPECT_EQ(b->ExportWeights(), copied);

  // What an actor checks before it copies: finite, else the first parameter that is not.
  EXPECT_TRUE(b->CheckFinite().ok());
  ASSERT_TRUE(b->ImportWeights(*NonFiniteWeights(a->ExportWeights())).ok());
  auto nan = b->CheckFinite();
  EXPECT_EQ(nan.code(), core::StatusCode::kCorruption);
  EXPECT_NE(nan.message().find("values that are not finite"), std::string::npos) << nan.ToString();

  PolicyConfig wider = c;
  wider.hidden = 64;
  auto w = std::move(Policy::Create(wider, 1)).value();
  auto st = w->CopyWeightsFrom(*a);
  EXPECT_EQ(st.code(), core::StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("hidden 64 vs 32"), std::string::npos) << st.ToString();
}

TEST(Policy, GloveEmbeddingsAndBadInput) {
  PolicyConfig c = Tiny();
  c.vocab_size = 2504;
  c.embed_dim = 50;
  c.glove_path = testing::R2RPath("embeddings.json.gz");
  ASSERT_TRUE(Policy::Create(c, 1).ok());
  c.embed_dim = 32;
  auto dim = Policy::Create(c, 1);
  EXPECT_NE(dim.status().message().find("50 dimensions"), std::string::npos) << dim.status().ToString();
  c = Tiny();
  c.glove_path = "/nonexistent/embeddings.json.gz";
  EXPECT_EQ(Policy::Create(c, 1).status().code(), core::StatusCode::kNotFound);
  c = Tiny();
  c.model = "transformer";
  EXPECT_EQ(Policy::Create(c, 1).status().code(), core::StatusCode::kInvalidArgument);
  c = Tiny();
  c.rgb_encoder_path = "/nonexistent/encoder.pt";
  EXPECT_EQ(Policy::Create(c, 1).status().code(), core::StatusCode::kInvalidArgument);
  // Bad episodes and tokens.
  auto p = std::move(Policy::Create(Tiny(), 1)).value();
  p->ResetStates(1);
  EXPECT_FALSE(p->StartEpisode(0, {5, 999}).ok());
  EXPECT_FALSE(p->StartEpisode(3, {5}).ok());
  auto eps = ToyEpisodes(Tiny(), 1, 3, 1);
  eps[0].oracle_action[1] = 7;
  EXPECT_FALSE(p->TrainStep({&eps[0]}, {}).ok());
  eps[0].rgb.pop_back();
  EXPECT_FALSE(p->TrainStep({&eps[0]}, {}).ok());
  EXPECT_FALSE(p->TrainStep({}, {}).ok());
  EXPECT_FALSE(p->Act({0}, {}, {}, {}, false, nullptr).ok());
  // Config JSON round trip and strictness.
  auto back = PolicyConfig::FromJson(Tiny().ToJson());
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->Architecture(), Tiny().Architecture());
  EXPECT_NE(PolicyConfig::FromJson(R"({"hidden": 32, "colour": 1})").status().message().find("'colour'"),
            std::string::npos);
}

TEST(Policy, TorchScriptEncodersLoadByPath) {
  const std::string path = ::testing::TempDir() + "/tile_encoder.pt";
  ASSERT_TRUE(testing::WriteTileEncoder(path, 4).ok());
  PolicyConfig c = Tiny();
  c.rgb_encoder_path = path;
  c.rgb_channels = 12;  // 3 channels tiled 4 times
  c.depth_encoder_path = path;
  c.depth_channels = 4;
  auto p = Policy::Create(c, 1);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  auto eps = ToyEpisodes(c, 2, 4, 5);
  auto st = (*p)->TrainStep({&eps[0], &eps[1]}, {});
  ASSERT_TRUE(st.ok()) << st.status().ToString();
  EXPECT_EQ(st->steps, 8);
  // The frozen encoder has no trainable weights: fewer parameters than the CNN policy.
  EXPECT_LT((*p)->num_parameters(), std::move(Policy::Create(Tiny(), 1)).value()->num_parameters());
  // Declaring the wrong channel count fails at the first forward pass, not with a crash.
  c.rgb_channels = 7;
  auto wrong = std::move(Policy::Create(c, 1)).value();
  EXPECT_FALSE(wrong->TrainStep({&eps[0]}, {}).ok());
}

// Frames whose targets a CNN can learn from the pixels: the top half of the
// view red (class 0) or blue (class 1), the bottom half grey (class 2); the
// room targets copy the top half's colour.
EncoderFrames ColourFrames(int size, size_t n, uint64_t seed) {
  EncoderFrames f;
  f.depth_size = f.rgb_size = size;
  f.category_classes = 3;
  f.room_classes = 2;
  f.frames = n;
  core::Rng rng(seed);
  for (size_t i = 0; i < n; ++i) {
    const bool red = rng.Bernoulli(0.5);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const bool top = y < size / 2;
        f.rgb.insert(f.rgb.end(), {uint8_t(top && red ? 220
                                           : top      ? 20
                                                      : 128),
                                   uint8_t(top ? 20 : 128),
                                   uint8_t(top && !red ? 220
                                           : top       ? 20
                                                       : 128)});
        f.depth.push_back(static_cast<uint16_t>(top ? (red ? 60000 : 20000) : 40000));
      }
    for (int cell = 0; cell < 16; ++cell) {
      const bool top = cell < 8;
      const int c = top ? (red ? 0 : 1) : 2;
      for (int k = 0; k < 3; ++k) f.category.push_back(k == c ? 1.0f : 0.0f);
      for (int k = 0; k < 2; ++k) f.room.push_back(k == (red ? 0 : 1) ? 1.0f : 0.0f);
    }
  }
  return f;
}

TEST(EncoderPretraining, LearnsTheLabelsAndLoadsFrozenIntoAPolicy) {
  PolicyConfig c = Tiny();
  EncoderPretrainOptions o;
  o.epochs = 12;
  o.batch = 32;
  o.progress = false;
  EncoderPretrainReport rep;
  auto bytes = PretrainEncoders(c, ColourFrames(c.rgb_size, 400, 1), o, &rep);
  ASSERT_TRUE(bytes.ok()) << bytes.status().ToString();
  // Held-out frames (10%): the colour of a cell is in its pixels.
  EXPECT_GT(rep.rgb_category_accuracy, 0.95);
  // The depth stripes tell the colours apart too (0.75: the grey half right, the top half guessed).
  EXPECT_GT(rep.depth_category_accuracy, 0.85);
  EXPECT_LT(rep.holdout_loss, 1.0);
  const std::string path = ::testing::TempDir() + "/encoders.law";
  ASSERT_TRUE(core::WriteFileAtomic(path, *bytes).ok());
  c.encoders_path = path;
  auto tuned = Policy::Create(c, 1);
  ASSERT_TRUE(tuned.ok()) << tuned.status().ToString();
  EXPECT_EQ((*tuned)->num_trained_parameters(), (*tuned)->num_parameters());  // loaded, not frozen
  c.freeze_encoders = true;
  auto frozen = Policy::Create(c, 1);
  ASSERT_TRUE(frozen.ok()) << frozen.status().ToString();
  EXPECT_LT((*frozen)->num_trained_parameters(), (*frozen)->num_parameters());
  auto eps = ToyEpisodes(c, 2, 4, 5);
  auto st = (*frozen)->TrainStep({&eps[0], &eps[1]}, {});
  ASSERT_TRUE(st.ok()) << st.status().ToString();
  EXPECT_FALSE(st->skipped);
  // Two policies made from the file act alike (the same encoders, the rest seeded alike).
  auto again = std::move(Policy::Create(c, 1)).value();
  EXPECT_TRUE(again->ExportWeights() == std::move(Policy::Create(c, 1)).value()->ExportWeights());
  // Encoders of another width are refused by name; a damaged file is one error.
  PolicyConfig wide = c;
  wide.rgb_channels = c.rgb_channels + 4;
  auto other = Policy::Create(wide, 1);
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.status().message().find("pretrained encoders are 'cnn depth_channels="), std::string::npos)
      << other.status().ToString();
  ASSERT_TRUE(core::WriteFileAtomic(path, bytes->substr(0, bytes->size() / 2)).ok());
  auto cut = Policy::Create(c, 1);
  ASSERT_FALSE(cut.ok());
  EXPECT_NE(cut.status().message().find(path), std::string::npos) << cut.status().ToString();
  // Frames that do not fit the policy are refused by value.
  auto small = ColourFrames(c.rgb_size * 2, 10, 1);
  EXPECT_NE(PretrainEncoders(Tiny(), small, o, nullptr).status().message().find("the policy takes depth"),
            std::string::npos);
}

TEST(Policy, SecondLabelsAverageTheLoss) {
  PolicyConfig c = Tiny();
  auto p = std::move(Policy::Create(c, 4)).value();
  auto eps = ToyEpisodes(c, 1, 6, 2);
  double single = p->Evaluate({&eps[0]}, {})->action_loss;
  eps[0].oracle_action_2 = eps[0].oracle_action;  // the same labels twice: same loss
  EXPECT_NEAR(p->Evaluate({&eps[0]}, {})->action_loss, single, 1e-6);
  for (auto& a : eps[0].oracle_action_2) a = (a + 1) % kNumActions;  // different labels: a different loss
  EXPECT_GT(std::fabs(p->Evaluate({&eps[0]}, {})->action_loss - single), 1e-4);
  eps[0].oracle_action_2.pop_back();
  EXPECT_FALSE(p->Evaluate({&eps[0]}, {}).ok());
}

TEST(Policy, FixedEncoderFeaturesTrainAsTheFrames) {
  PolicyConfig c = Tiny();
  c.freeze_encoders = true;  // the random CNNs, frozen: fixed like pretrained ones
  auto with = std::move(Policy::Create(c, 6)).value();
  auto without = std::move(Policy::Create(c, 6)).value();
  ASSERT_TRUE(with->EncodersFixed());
  auto eps = ToyEpisodes(c, 3, 5, 9);
  auto shorter = ToyEpisodes(c, 1, 2, 10);
  eps.push_back(shorter[0]);
  std::vector<const EpisodeData*> all;
  for (auto& e : eps) all.push_back(&e);
  auto features = with->EncodeFixed(all);
  ASSERT_TRUE(features.ok()) << features.status().ToString();
  ASSERT_EQ(features->size(), 4u);
  // Per frame (depth_channels + rgb_channels) x 16 floats.
  EXPECT_EQ(with->FeatureBytes(*(*features)[3]), 2u * (c.depth_channels + c.rgb_channels) * 16 * sizeof(float));
  // Episodes 0 and 3 come as features without frames, 1 and 2 as frames: a mixed
  // batch trains as the frames alone do, step after step.
  std::vector<EpisodeData> cached = eps;
  for (int k : {0, 3}) {
    cached[k].features = (*features)[k];
    cached[k].depth.clear();
    cached[k].rgb.clear();
  }
  std::vector<const EpisodeData*> mixed;
  for (auto& e : cached) mixed.push_back(&e);
  for (int step = 0; step < 5; ++step) {
    auto a = with->TrainStep(mixed, {}), b = without->TrainStep(all, {});
    ASSERT_TRUE(a.ok() && b.ok()) << a.status().ToString() << b.status().ToString();
    EXPECT_NEAR(a->loss, b->loss, 1e-5 * std::fabs(b->loss)) << step;
    EXPECT_EQ(a->steps, b->steps);
  }
  // Restoring the same weights keeps the features current; other encoder weights
  // (another seed's CNNs) make them stale, and training refuses them by name.
  const std::string weights = with->ExportWeights();
  ASSERT_TRUE(with->ImportWeights(weights).ok());
  EXPECT_TRUE(with->FeaturesCurrent(*cached[0].features));
  EXPECT_TRUE(with->TrainStep(mixed, {}).ok());
  EXPECT_FALSE(without->FeaturesCurrent(*cached[0].features));  // another policy's
  ASSERT_TRUE(with->ImportWeights(std::move(Policy::Create(c, 7)).value()->ExportWeights()).ok());
  EXPECT_FALSE(with->FeaturesCurrent(*cached[0].features));
  auto stale = with->TrainStep(mixed, {});
  ASSERT_FALSE(stale.ok());
  EXPECT_NE(stale.status().message().find("other encoder weights"), std::string::npos) << stale.status().ToString();
  // Features that do not match the episode's steps, or an episode with neither
  // features nor frames, are one error each.
  cached[1].features = (*features)[3];  // 2 frames for a 5-step episode
  EXPECT_FALSE(without->TrainStep({&cached[1]}, {}).ok());
  cached[3].features = nullptr;
  auto none = without->TrainStep({&cached[3]}, {});
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("has 0 depth and 0 RGB values"), std::string::npos)
      << none.status().ToString();
  // Trained encoders have no fixed features.
  auto trained = std::move(Policy::Create(Tiny(), 6)).value();
  EXPECT_FALSE(trained->EncodersFixed());
  EXPECT_FALSE(trained->EncodeFixed(all).ok());
}

// --- devices (Policy::Create's third argument) ---

std::vector<double> TrainLosses(Policy& p, const PolicyConfig& c, int steps) {
  auto eps = ToyEpisodes(c, 3, 7, 21);
  std::vector<const EpisodeData*> batch = {&eps[0], &eps[1], &eps[2]};
  std::vector<double> losses;
  for (int i = 0; i < steps; ++i) {
    auto st = p.TrainStep(batch, {});
    EXPECT_TRUE(st.ok()) << st.status().ToString();
    losses.push_back(st.ok() ? st->loss : -1);
  }
  losses.push_back(p.Evaluate(batch, {})->loss);
  return losses;
}

TEST(PolicyDevice, CpuTrainsExactlyAsTheDefault) {
  for (const char* model : {"cma", "seq2seq"}) {
    PolicyConfig c = Tiny(model);
    auto by_default = std::move(Policy::Create(c, 6)).value();
    auto cpu = Policy::Create(c, 6, "cpu");
    ASSERT_TRUE(cpu.ok()) << cpu.status().ToString();
    EXPECT_EQ((*cpu)->ExportWeights(), by_default->ExportWeights()) << model;
    EXPECT_EQ(TrainLosses(**cpu, c, 4), TrainLosses(*by_default, c, 4)) << model;
    EXPECT_EQ((*cpu)->ExportWeights(), by_default->ExportWeights()) << model;
  }
  EXPECT_TRUE(Policy::Create(Tiny(), 6, "cpu:0").ok());
}

TEST(PolicyDevice, CudaWithoutAGpuIsAClearError) {
  auto probe = Policy::Create(Tiny(), 1, "cuda");
  if (probe.ok()) GTEST_SKIP() << "this LibTorch has CUDA and a GPU is visible (PolicyDevice.CudaTrains covers it)";
  for (const char* device : {"cuda", "cuda:0", "cuda:3"}) {
    auto p = Policy::Create(Tiny(), 1, device);
    ASSERT_FALSE(p.ok()) << device;
    EXPECT_EQ(p.status().code(), core::StatusCode::kUnavailable) << p.status().ToString();
    EXPECT_NE(p.status().message().find("device '" + std::string(device) + "'"), std::string::npos)
        << p.status().ToString();
    EXPECT_NE(p.status().message().find("this LibTorch has no CUDA, or no GPU is visible"), std::string::npos)
        << p.status().ToString();
  }
}

TEST(PolicyDevice, UnknownDevicesAreInvalidArgument) {
  for (const char* device : {"tpu", "cuda:x", "gpu", "", "cpu:1", "mps", "cuda:-2"}) {
    auto p = Policy::Create(Tiny(), 1, device);
    ASSERT_FALSE(p.ok()) << device;
    EXPECT_EQ(p.status().code(), core::StatusCode::kInvalidArgument) << device << ": " << p.status().ToString();
    EXPECT_NE(p.status().message().find("device '" + std::string(device) + "' is not cpu, cuda or cuda:N"),
              std::string::npos)
        << p.status().ToString();
  }
}

// Runs only where this LibTorch has CUDA and a GPU is visible (not on this project's
// CI machines): training on the GPU, and bytes that move between a GPU and a CPU policy.
TEST(PolicyDevice, CudaTrainsAndItsBytesLoadOnTheCpu) {
  PolicyConfig c = Tiny();
  auto gpu_or = Policy::Create(c, 6, "cuda");
  if (!gpu_or.ok()) GTEST_SKIP() << gpu_or.status().ToString();
  auto gpu = std::move(gpu_or).value();
  auto cpu = std::move(Policy::Create(c, 6)).value();
  // The fused kernels are CPU code: a CUDA policy asked for them trains eager.
  EXPECT_EQ(gpu->train_kernels(), TrainKernels::kEager);
  EXPECT_EQ(cpu->train_kernels(), TrainKernels::kFused);
  EXPECT_EQ(gpu->ExportWeights(), cpu->ExportWeights());  // the same initial weights, exported as CPU tensors
  auto lg = TrainLosses(*gpu, c, 4), lc = TrainLosses(*cpu, c, 4);
  ASSERT_EQ(lg.size(), lc.size());
  for (size_t i = 0; i < lg.size(); ++i) EXPECT_NEAR(lg[i], lc[i], 1e-3 * std::max(1.0, lc[i])) << i;
  auto eps = ToyEpisodes(c, 2, 5, 9);
  std::vector<const EpisodeData*> batch = {&eps[0], &eps[1]};
  auto other = std::move(Policy::Create(c, 7)).value();
  ASSERT_TRUE(other->ImportWeights(gpu->ExportWeights()).ok());
  ASSERT_TRUE(other->ImportOptimizer(gpu->ExportOptimizer()).ok());
  EXPECT_NEAR(other->Evaluate(batch, {})->loss, gpu->Evaluate(batch, {})->loss, 1e-4);
  ASSERT_TRUE(gpu->ImportWeights(cpu->ExportWeights()).ok());
  ASSERT_TRUE(gpu->ImportOptimizer(cpu->ExportOptimizer()).ok());
  EXPECT_NEAR(gpu->Evaluate(batch, {})->loss, cpu->Evaluate(batch, {})->loss, 1e-4);
  ASSERT_TRUE(gpu->TrainStep(batch, {}).ok());
  // Acting on the GPU.
  gpu->ResetStates(2);
  ASSERT_TRUE(gpu->StartEpisode(0, eps[0].tokens).ok());
  ASSERT_TRUE(gpu->StartEpisode(1, eps[1].tokens).ok());
  std::vector<float> depth(2 * 16 * 16, 0.5f);
  auto a = gpu->Act({0, 1}, {&depth[0], &depth[256]}, {&eps[0].rgb[0], &eps[1].rgb[0]}, {-1, -1}, false, nullptr);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_EQ(a->size(), 2u);
}

}  // namespace
}  // namespace law::policy
