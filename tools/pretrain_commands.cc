// `law pretrain-encoders`: the policy's visual encoders pretrained on the
// simulator's own labels (common/policy/encoder_pretrain.h). Frames are views
// from the training split's houses, taken along its episodes' ground-truth
// paths (the places an agent of that split stands) with the heading turned
// off the path by up to 90 degrees either way; each frame's targets are, per
// cell of a 4x4 grid, the share of its pixels of each category and of each
// room type, from a label render of the same view. No instruction, action or
// oracle is used.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <thread>

#include "common/config/train_config.h"
#include "common/core/fileio.h"
#include "common/core/progress.h"
#include "common/core/rng.h"
#include "common/eval/evaluator.h"
#include "common/policy/encoder_pretrain.h"
#include "common/render/renderer.h"
#include "common/scene/semantics.h"
#include "common/store/trajectory.h"
#include "tools/commands.h"

namespace law::tools {
namespace {

using core::Result;
using core::Status;

struct PretrainArgs {
  std::string config, out;
  std::vector<std::string> overrides;
  int frames = 40000, epochs = 8, batch = 64;
  double lr = 1e-3;
  uint64_t seed = 0;
};

constexpr int kLabelSize = 32;                                          // the label render: 8x8 pixels per target cell
const int kCategories = static_cast<int>(scene::Category::kCount) + 1;  // + nothing
const int kRooms = static_cast<int>(scene::RoomType::kCount) + 1;       // + no room

// Per 4x4 cell of a kLabelSize view, the share of its pixels of each class
// (the last class: a miss or a triangle without the label), into out[16 x classes].
void CellShares(const std::vector<int32_t>& label, int classes, float* out) {
  const int cell = kLabelSize / 4;
  std::fill(out, out + 16 * classes, 0.0f);
  for (int y = 0; y < kLabelSize; ++y)
    for (int x = 0; x < kLabelSize; ++x) {
      int c = label[static_cast<size_t>(y) * kLabelSize + x];
      if (c < 0 || c >= classes - 1) c = classes - 1;
      out[((y / cell) * 4 + x / cell) * classes + c] += 1.0f / (cell * cell);
    }
}

Result<policy::EncoderFrames> SampleFrames(const config::TrainConfig& cfg, const eval::SplitWorlds& split, int n,
                                           uint64_t seed) {
  policy::EncoderFrames f;
  f.depth_size = cfg.policy.depth_size;
  f.rgb_size = cfg.policy.rgb_size;
  f.category_classes = kCategories;
  f.room_classes = kRooms;
  const auto& eps = split.split.data.episodes;
  if (eps.empty()) return Status::InvalidArgument("{}: split '{}' has no episodes", cfg.dataset_dir, cfg.split);
  core::Rng rng(core::DeriveSeed(seed, "encoder-frames"));
  const size_t D = static_cast<size_t>(f.depth_size), R = static_cast<size_t>(f.rgb_size);
  std::vector<float> depth(D * D);
  std::vector<int32_t> category(kLabelSize * kLabelSize), room(kLabelSize * kLabelSize);
  core::Progress progress("frames", static_cast<uint64_t>(n), "frames");
  for (int i = 0; i < n; ++i) {
    const auto& ep = eps[rng.UniformInt(0, static_cast<int64_t>(eps.size()) - 1)];
    const auto* gt = split.split.Gt(ep.episode_id);
    const auto& path = gt && gt->locations.size() >= 2 ? gt->locations : ep.reference_path;
    if (path.size() < 2) continue;
    const size_t k = static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(path.size()) - 2));
    const geometry::Vec3 p = path[k], q = path[k + 1];
    // Heading along the path (habitat: 0 looks along -z, positive turns left), then off it.
    const float along = std::atan2(-(q.x() - p.x()), -(q.z() - p.z()));
    const float heading = along + static_cast<float>(rng.Uniform() - 0.5) * 3.14159265f;
    const geometry::Pose pose{p, geometry::QuatFromHeading(heading)};
    LAW_ASSIGN_OR_RETURN(auto world, split.worlds->Get(ep.scene_id));
    const auto& sem = world->scene().semantics;
    render::CameraSpec dcam, rcam, lcam;
    dcam.width = dcam.height = f.depth_size;
    rcam.width = rcam.height = f.rgb_size;
    lcam.width = lcam.height = kLabelSize;
    const size_t at_rgb = f.rgb.size();
    f.rgb.resize(at_rgb + R * R * 3);
    LAW_RETURN_IF_ERROR(world->renderer().Render(pose, dcam, depth.data(), nullptr));
    LAW_RETURN_IF_ERROR(world->renderer().Render(pose, rcam, nullptr, f.rgb.data() + at_rgb));
    LAW_RETURN_IF_ERROR(
        world->renderer().Render(pose, lcam, nullptr, nullptr, category.data(), render::TraceMode::kAuto, room.data()));
    for (float v : depth) f.depth.push_back(store::QuantizeDepth(v));
    for (auto& r : room)  // room id -> room type
      r = sem && r >= 0 && static_cast<size_t>(r) < sem->rooms.size() ? static_cast<int32_t>(sem->rooms[r].type) : -1;
    f.category.resize(f.category.size() + 16 * kCategories);
    CellShares(category, kCategories, f.category.data() + f.category.size() - 16 * kCategories);
    f.room.resize(f.room.size() + 16 * kRooms);
    CellShares(room, kRooms, f.room.data() + f.room.size() - 16 * kRooms);
    ++f.frames;
    progress.Add();
  }
  progress.Finish();
  return f;
}

Status RunPretrain(const PretrainArgs& a) {
  LAW_ASSIGN_OR_RETURN(auto cfg, config::TrainConfig::FromFile(a.config, a.overrides));
  LAW_ASSIGN_OR_RETURN(auto split, eval::OpenSplit(cfg.dataset_dir, cfg.split, cfg.scenes_dir));
  LAW_ASSIGN_OR_RETURN(auto frames, SampleFrames(cfg, split, a.frames, a.seed));
  policy::EncoderPretrainOptions o;
  o.epochs = a.epochs;
  o.batch = a.batch;
  o.lr = a.lr;
  o.seed = a.seed;
  policy::SetComputeThreads(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  policy::EncoderPretrainReport rep;
  LAW_ASSIGN_OR_RETURN(std::string bytes, policy::PretrainEncoders(cfg.policy, frames, o, &rep));
  LAW_RETURN_IF_ERROR(core::WriteFileAtomic(a.out, bytes));
  std::printf(
      "pretrain-encoders: %zu frames of %s/%s (%d%% held out), %d epochs in %.0f s: loss %.3f (held out %.3f); "
      "held-out cells classed right: depth category %.3f room %.3f, rgb category %.3f room %.3f\nwrote %s\n",
      frames.frames, cfg.dataset_dir.c_str(), cfg.split.c_str(), static_cast<int>(100 * o.holdout), o.epochs,
      rep.seconds, rep.train_loss, rep.holdout_loss, rep.depth_category_accuracy, rep.depth_room_accuracy,
      rep.rgb_category_accuracy, rep.rgb_room_accuracy, a.out.c_str());
  return Status::Ok();
}

}  // namespace

void RegisterPretrainCommands(CLI::App& app) {
  auto a = std::make_shared<PretrainArgs>();
  auto* c = app.add_subcommand("pretrain-encoders",
                               "pretrain the policy's visual encoders on the simulator's category and room labels");
  c->add_option("--config", a->config, "training config (YAML): the dataset and the policy's sizes")->required();
  c->add_option("--out", a->out, "encoders file (policy.encoders)")->required();
  c->add_option("--set", a->overrides, "override a config key: section.key=value (repeatable)");
  c->add_option("--frames", a->frames, "views to learn from")->check(CLI::Range(100, 10000000));
  c->add_option("--epochs", a->epochs, "passes over the frames")->check(CLI::Range(1, 1000));
  c->add_option("--batch", a->batch, "frames per step")->check(CLI::Range(1, 4096));
  c->add_option("--lr", a->lr, "Adam's learning rate");
  c->add_option("--seed", a->seed, "frames and initial weights");
  c->callback([a] { Finish(RunPretrain(*a)); });
}

}  // namespace law::tools
