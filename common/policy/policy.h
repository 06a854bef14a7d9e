// The navigation policy: CMA (Cross-Modal Attention, VLN-CE) and a Seq2Seq
// baseline in LibTorch. This header is torch-free: everything crosses the
// boundary as project types, and LibTorch stays inside this module's .cc files and
// its internal headers (networks.h, loss.h).
//
// Thread safety: a Policy is not thread-safe; give each actor thread its own.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/agent/agent.h"
#include "common/core/rng.h"
#include "common/core/status.h"

namespace law::policy {

struct PolicyConfig {
  std::string model = "cma";  // "cma" or "seq2seq"
  // Sizes. The defaults are the CPU configuration: the paper's structure at a
  // smaller size; Paper() gives the paper's sizes.
  int hidden = 128;      // GRU sizes (paper 512)
  int text_hidden = 64;  // BiLSTM per direction (paper 128)
  int embed_dim = 50;    // word embedding (GloVe 50-d)
  int vocab_size = 2504;
  int depth_size = 64;      // depth input, square (paper 256)
  int rgb_size = 64;        // RGB input, square (paper 224)
  int depth_channels = 32;  // depth encoder spatial features (paper 128)
  int rgb_channels = 64;    // RGB encoder spatial features (paper 2048)
  int spatial_embed = 16;   // learned embedding of the 4x4 cells (paper 64)
  int depth_out = 32;       // depth feature after its linear (paper 128)
  int rgb_out = 64;         // RGB feature after its linear (paper 256)
  int action_embed = 32;    // previous action (5 entries: none + 4)
  // The two GRUs' initial weights: orthogonal with zero biases (habitat's
  // RNNStateEncoder.layer_init, which VLN-CE's CMA uses), or LibTorch's uniform default.
  bool rnn_orthogonal_init = false;
  bool freeze_embeddings = true;
  std::string glove_path;          // embeddings.json.gz; empty = learned embeddings
  std::string depth_encoder_path;  // optional TorchScript encoders: [N,1,D,D] -> [N,C,4,4]
  std::string rgb_encoder_path;    //                                 [N,3,R,R] -> [N,C,4,4]
  // Pretrained CNN encoders (PretrainEncoders, encoder_pretrain.h) loaded into
  // the policy's two encoders when it is made; frozen (not trained, and run
  // without gradients) when freeze_encoders is set, as VLN-CE keeps its ResNets.
  std::string encoders_path;
  bool freeze_encoders = false;

  // Every field once, with its config key: ToJson/FromJson and the training
  // config's policy.* YAML keys are generated from this list.
  template <typename Self, typename F>
  static void VisitFields(Self& c, F&& f) {
    f("model", c.model);
    f("hidden", c.hidden);
    f("text_hidden", c.text_hidden);
    f("embed_dim", c.embed_dim);
    f("vocab_size", c.vocab_size);
    f("depth_size", c.depth_size);
    f("rgb_size", c.rgb_size);
    f("depth_channels", c.depth_channels);
    f("rgb_channels", c.rgb_channels);
    f("spatial_embed", c.spatial_embed);
    f("depth_out", c.depth_out);
    f("rgb_out", c.rgb_out);
    f("action_embed", c.action_embed);
    f("rnn_orthogonal_init", c.rnn_orthogonal_init);
    f("freeze_embeddings", c.freeze_embeddings);
    f("glove", c.glove_path);
    f("depth_encoder", c.depth_encoder_path);
    f("rgb_encoder", c.rgb_encoder_path);
    f("encoders", c.encoders_path);
    f("freeze_encoders", c.freeze_encoders);
  }

  static PolicyConfig Paper();
  // This config for a policy whose weights are loaded right after (ImportWeights):
  // no file to read (GloVe, pretrained encoders), since the weights hold them.
  PolicyConfig ForImport() const;
  std::string ToJson() const;
  static core::Result<PolicyConfig> FromJson(const std::string& json);
  // Fields that shape the weights, as "name=value" lines; Diff lists the differences.
  std::string Architecture() const;
  std::string Diff(const PolicyConfig& other) const;  // "" when the architectures match
  core::Status Validate() const;
};

using agent::kNumActions;

// The threads LibTorch's CPU kernels use in this process (intra-op, OpenMP):
// set per phase by the learner (both cores while the actors are paused).
void SetComputeThreads(int threads);
int ComputeThreads();

// What a policy's fixed visual encoders (frozen CNNs or TorchScript modules) make
// of an episode's frames: opaque outside this module (Policy::EncodeFixed).
struct FixedFeatures;

// The kernels of the training pass (TrainStep, Evaluate): fused (fused.h: the
// recurrences and the per-episode text attention as C++ loops over episodes packed
// without padding; CPU only) or eager (LibTorch's modules over padded batches: the
// reference the fused kernels are tested against, and what runs on a CUDA device).
// Both compute the same function of the weights, up to float rounding.
enum class TrainKernels { kFused, kEager };

// One recorded episode, ready for training: per step the observation, the
// previous taken action (-1 at step 0), the oracle action and the progress target.
struct EpisodeData {
  std::vector<int> tokens;  // instruction tokens (padding allowed)
  int steps = 0;
  std::vector<uint16_t> depth;       // steps x depth_size^2, depth in [0,1] scaled to 65535
  std::vector<uint8_t> rgb;          // steps x rgb_size^2 x 3
  std::vector<int> prev_action;      // steps
  std::vector<int> oracle_action;    // steps
  std::vector<int> oracle_action_2;  // empty, or steps: a second label (mixed G+L supervision);
                                     // the episode's action loss is then the mean of both
  std::vector<float> progress;       // steps, in [0, 1]
  // The frames' features from Policy::EncodeFixed: when set, training uses them
  // and depth / rgb may be empty (the trainer keeps features, not frames).
  std::shared_ptr<const FixedFeatures> features;
};

struct LossParams {
  float inflection_coef = 3.2f;  // weight of steps whose oracle action differs from the previous one
  float progress_alpha = 1.0f;   // weight of the progress-monitor MSE
  float stop_weight = 1.0f;      // extra factor on steps labelled STOP (1: VLN-CE's loss)
};

struct TrainStats {
  double loss = 0;
  double action_loss = 0;
  double progress_loss = 0;
  double accuracy = 0;  // greedy action == oracle action, over valid steps
  int steps = 0;
  // Steps the network computed: `steps` on the fused kernels; on the eager modules
  // the batch padded to its longest episode (T x B), the rest padding.
  int computed_steps = 0;
  double grad_norm = 0;  // L2 norm of the gradient before clipping (NaN when skipped for the loss)
  bool skipped = false;  // a non-finite loss or gradient: no update was made
};

// Inflection weights: coef where the action differs from the previous step's (step 0 counts), else 1.
std::vector<float> InflectionWeights(const std::vector<int>& actions, float coef);
// A step's loss weight: its inflection weight, times stop_weight where the label is STOP.
std::vector<float> StepWeights(const std::vector<int>& actions, const LossParams& params);

// The VLN-CE loss from given logits (for tests and tools): per episode b,
// sum_t w_t CE_t / sum_t w_t, averaged over episodes, plus alpha * the masked MSE of
// progress. logits[b][t] has kNumActions values.
double LossFromLogits(const std::vector<std::vector<std::vector<float>>>& logits,
                      const std::vector<std::vector<int>>& actions, const std::vector<std::vector<float>>& progress_hat,
                      const std::vector<std::vector<float>>& progress, const LossParams& params);

// What an actor needs: batched acting with recurrent state per environment, and
// loading the weights it acts with.
class ActingPolicy {
 public:
  virtual ~ActingPolicy() = default;

  virtual const PolicyConfig& config() const = 0;
  virtual int64_t num_parameters() const = 0;
  // Those that training updates (all but frozen embeddings and frozen encoders).
  virtual int64_t num_trained_parameters() const = 0;

  virtual void ResetStates(int num_envs) = 0;
  // Starts an episode in env slot `env` with its instruction.
  virtual core::Status StartEpisode(int env, const std::vector<int>& tokens) = 0;
  // One step for the envs in `envs`: depth[i] and rgb[i] are env envs[i]'s
  // observation (depth_size^2 floats in [0,1]; rgb_size^2*3 bytes), prev_action[i]
  // its last action (-1 at the start). Greedy (argmax) or sampled with `rng`.
  virtual core::Result<std::vector<int>> Act(const std::vector<int>& envs, const std::vector<const float*>& depth,
                                             const std::vector<const uint8_t*>& rgb,
                                             const std::vector<int>& prev_action, bool sample, core::Rng* rng) = 0;

  // Bytes from Policy::ExportWeights. Refuses a mismatched architecture with an
  // error naming every differing field.
  virtual core::Status ImportWeights(const std::string& bytes) = 0;
  // Every parameter and buffer of `other`, a policy of the same architecture:
  // what ImportWeights(other's ExportWeights()) does, without making and parsing
  // the bytes (an actor applies the weights its link already imported to check
  // them). Another architecture is refused as ImportWeights refuses it.
  virtual core::Status CopyWeightsFrom(const ActingPolicy& other) = 0;
};

// The learner's policy: acting plus training and the bytes it checkpoints.
class Policy : public ActingPolicy {
 public:
  // `device` is where the modules live and the batches run: "cpu", or "cuda" /
  // "cuda:N" when this LibTorch was built with CUDA and a GPU is visible (Unavailable
  // otherwise); any other string is InvalidArgument. The same seed gives the same
  // initial weights on every device. Results (stats, actions) and the weights and
  // optimizer bytes are always on the CPU, so a CUDA learner's bytes load on CPU actors.
  static core::Result<std::unique_ptr<Policy>> Create(const PolicyConfig& config, uint64_t seed,
                                                      const std::string& device = "cpu");

  // --- training ---
  virtual void SetLearningRate(double lr) = 0;
  // Gradients whose L2 norm exceeds `max_norm` are scaled down to it before the
  // step (0: no clipping).
  virtual void SetGradClip(double max_norm) = 0;
  // Fused by default; train_kernels() is the kind in use (eager on a CUDA device).
  virtual void SetTrainKernels(TrainKernels kernels) = 0;
  virtual TrainKernels train_kernels() const = 0;
  // One Adam step on a batch of whole episodes (padded and masked, no
  // truncation). A loss or gradient that is not finite makes no update: the
  // step is reported with skipped = true and the weights stay as they were.
  virtual core::Result<TrainStats> TrainStep(const std::vector<const EpisodeData*>& batch, const LossParams& p) = 0;
  // Ok when every parameter is finite; else an error naming the first that is not.
  virtual core::Status CheckFinite() const = 0;
  // Loss and accuracy without updating (no gradient).
  virtual core::Result<TrainStats> Evaluate(const std::vector<const EpisodeData*>& batch, const LossParams& p) = 0;

  // --- features of fixed encoders ---
  // True when neither visual encoder is trained (freeze_encoders, or TorchScript
  // encoders): a frame's features then stay the same until ImportWeights, so a
  // trainer may compute them once per record and train on them in every later
  // pass, as VLN-CE's DAgger stores its frozen ResNets' features, not frames.
  virtual bool EncodersFixed() const = 0;
  // The features of each episode's frames (one batched pass), for EpisodeData::
  // features; InvalidArgument unless EncodersFixed(). Features made before an
  // ImportWeights are refused by training (they belong to other encoder weights).
  virtual core::Result<std::vector<std::shared_ptr<const FixedFeatures>>> EncodeFixed(
      const std::vector<const EpisodeData*>& episodes) = 0;
  // Their size in memory, and whether this policy's encoder weights made them
  // (training refuses features that are not current).
  virtual size_t FeatureBytes(const FixedFeatures& f) const = 0;
  virtual bool FeaturesCurrent(const FixedFeatures& f) const = 0;

  // --- weights (for the wire and checkpoints) ---
  // Bytes = magic, architecture text, parameters.
  virtual std::string ExportWeights() const = 0;
  virtual std::string ExportOptimizer() const = 0;
  virtual core::Status ImportOptimizer(const std::string& bytes) = 0;
};

// The element-wise mean of weights (ExportWeights bytes) of one architecture, as
// weights: checkpoint averaging (Polyak; SWA's average of the checkpoints along one
// run). Every floating-point parameter and buffer is averaged (a tensor equal in all,
// such as frozen encoders, stays exactly as it is); others (counters) are the last
// one's. An empty list, unreadable bytes or another architecture is an error naming
// which weights (0-based) and what differs.
core::Result<std::string> AverageWeights(const std::vector<std::string>& weights);

// `weights` with every floating-point value NaN (the same architecture and
// bytes otherwise): what the weights contract's tests send an actor.
core::Result<std::string> NonFiniteWeights(const std::string& weights);

// The named tensors of weights (ExportWeights bytes), flattened, for tools and tests.
core::Result<std::vector<std::pair<std::string, std::vector<float>>>> WeightTensors(const std::string& weights);

}  // namespace law::policy
