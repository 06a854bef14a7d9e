#include "common/policy/encoder_pretrain.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <sstream>

#include "common/core/framing.h"
#include "common/core/progress.h"
#include "common/core/rng.h"
#include "common/policy/networks.h"

namespace law::policy {
namespace {

using core::Result;
using core::Status;
using torch::Tensor;
namespace nn = torch::nn;

constexpr uint32_t kEncodersMagic = core::FourCC("LAWE");
constexpr uint32_t kEncodersVersion = 1;

// What shapes the encoders' weights (their input sizes do not: they pool to 4x4).
std::string EncoderArchitecture(const PolicyConfig& c) {
  return "cnn depth_channels=" + std::to_string(c.depth_channels) + " rgb_channels=" + std::to_string(c.rgb_channels);
}

// The two encoders under the names the file uses.
struct EncodersImpl : nn::Module {
  EncodersImpl(CnnEncoder d, CnnEncoder r) {
    depth = register_module("depth", d);
    rgb = register_module("rgb", r);
  }
  CnnEncoder depth{nullptr}, rgb{nullptr};
};
TORCH_MODULE(Encoders);

Status CheckFrames(const PolicyConfig& c, const EncoderFrames& d) {
  const size_t n = d.frames, D = static_cast<size_t>(d.depth_size), R = static_cast<size_t>(d.rgb_size);
  if (n == 0) return Status::InvalidArgument("encoder pretraining: no frames");
  if (d.depth_size != c.depth_size || d.rgb_size != c.rgb_size)
    return Status::InvalidArgument("encoder pretraining: frames of depth {} rgb {}, the policy takes depth {} rgb {}",
                                   d.depth_size, d.rgb_size, c.depth_size, c.rgb_size);
  if (d.category_classes < 2 || d.room_classes < 2)
    return Status::InvalidArgument("encoder pretraining: {} category and {} room classes (need 2 or more each)",
                                   d.category_classes, d.room_classes);
  if (d.depth.size() != n * D * D || d.rgb.size() != n * R * R * 3 ||
      d.category.size() != n * 16 * static_cast<size_t>(d.category_classes) ||
      d.room.size() != n * 16 * static_cast<size_t>(d.room_classes))
    return Status::InvalidArgument("encoder pretraining: buffers do not hold {} frames of the given sizes", n);
  return Status::Ok();
}

struct Batch {
  Tensor depth, rgb, category, room;  // [B,1,D,D], [B,3,R,R], [B,C,4,4], [B,Rm,4,4]
};

Batch Make(const EncoderFrames& d, const std::vector<size_t>& idx) {
  const int64_t B = static_cast<int64_t>(idx.size()), D = d.depth_size, R = d.rgb_size;
  Batch b;
  b.depth = torch::empty({B, 1, D, D});
  Tensor rgb = torch::empty({B, R, R, 3}, torch::kUInt8);
  b.category = torch::empty({B, 16, d.category_classes});
  b.room = torch::empty({B, 16, d.room_classes});
  float* dp = b.depth.data_ptr<float>();
  for (int64_t i = 0; i < B; ++i) {
    const size_t f = idx[i];
    const uint16_t* src = d.depth.data() + f * D * D;
    for (int64_t k = 0; k < D * D; ++k) dp[i * D * D + k] = src[k] / 65535.0f;
    std::memcpy(rgb[i].data_ptr<uint8_t>(), d.rgb.data() + f * R * R * 3, static_cast<size_t>(R * R * 3));
    std::memcpy(b.category[i].data_ptr<float>(), d.category.data() + f * 16 * d.category_classes,
                sizeof(float) * 16 * d.category_classes);
    std::memcpy(b.room[i].data_ptr<float>(), d.room.data() + f * 16 * d.room_classes,
                sizeof(float) * 16 * d.room_classes);
  }
  b.rgb = rgb.permute({0, 3, 1, 2}).to(torch::kFloat).div(255.0);  // as NetImpl::EncodeRgb converts
  // Cells as the 4x4 output grid lays them out: [B, classes, 4, 4].
  b.category = b.category.permute({0, 2, 1}).reshape({B, d.category_classes, 4, 4});
  b.room = b.room.permute({0, 2, 1}).reshape({B, d.room_classes, 4, 4});
  return b;
}

// Cross-entropy against a target distribution, per cell, averaged over cells and frames.
Tensor SoftCe(const Tensor& logits, const Tensor& target) {
  return -(target * torch::log_softmax(logits, 1)).sum(1).mean();
}

// Cells whose most likely class is the target's.
double Accuracy(const Tensor& logits, const Tensor& target) {
  return (logits.argmax(1) == target.argmax(1)).to(torch::kFloat).mean().item<double>();
}

}  // namespace

Status LoadEncoders(const std::string& bytes, const PolicyConfig& config, CnnEncoder& depth, CnnEncoder& rgb) {
  LAW_ASSIGN_OR_RETURN(core::FrameView frame,
                       core::DecodeFrame(bytes, kEncodersMagic, kEncodersVersion, "pretrained encoders"));
  core::ByteReader r(frame.payload, "pretrained encoders");
  LAW_ASSIGN_OR_RETURN(std::string_view arch, r.Bytes("architecture"));
  LAW_ASSIGN_OR_RETURN(std::string_view params, r.Bytes("parameters"));
  LAW_RETURN_IF_ERROR(r.ExpectEnd());
  if (arch != EncoderArchitecture(config))
    return Status::InvalidArgument("pretrained encoders are '{}', the policy's '{}'", arch,
                                   EncoderArchitecture(config));
  try {
    Encoders holder(depth, rgb);
    std::istringstream in{std::string(params)};
    torch::serialize::InputArchive archive;
    archive.load_from(in, torch::kCPU);
    holder->load(archive);
  } catch (const std::exception& e) {
    return Status::Corruption("pretrained encoders: {}", std::string(e.what()).substr(0, 200));
  }
  return Status::Ok();
}

Result<std::string> PretrainEncoders(const PolicyConfig& c, const EncoderFrames& d, const EncoderPretrainOptions& o,
                                     EncoderPretrainReport* report) {
  LAW_RETURN_IF_ERROR(c.Validate());
  LAW_RETURN_IF_ERROR(CheckFrames(c, d));
  if (o.epochs < 1 || o.batch < 1 || !(o.lr > 0) || !(o.holdout >= 0 && o.holdout < 1))
    return Status::InvalidArgument("encoder pretraining: need epochs, batch >= 1, lr > 0, 0 <= holdout < 1");
  const auto t0 = std::chrono::steady_clock::now();
  try {
    torch::manual_seed(o.seed);
    CnnEncoder depth(1, c.depth_channels), rgb(3, c.rgb_channels);
    const int classes = d.category_classes + d.room_classes;
    nn::Conv2d depth_head(nn::Conv2dOptions(c.depth_channels, classes, 1)),
        rgb_head(nn::Conv2dOptions(c.rgb_channels, classes, 1));
    std::vector<Tensor> params;
    for (nn::Module* m : std::initializer_list<nn::Module*>{depth.get(), rgb.get(), depth_head.get(), rgb_head.get()})
      for (auto& p : m->parameters()) params.push_back(p);
    torch::optim::Adam opt(params, torch::optim::AdamOptions(o.lr));
    const size_t n_train = std::max<size_t>(1, static_cast<size_t>(d.frames * (1.0 - o.holdout)));
    std::vector<size_t> train(n_train), held;
    for (size_t i = 0; i < n_train; ++i) train[i] = i;
    for (size_t i = n_train; i < d.frames; ++i) held.push_back(i);
    // Loss of one batch: both encoders, both targets.
    auto loss_of = [&](const Batch& b, double* acc = nullptr) {
      Tensor ld = depth_head->forward(depth->forward(b.depth)), lr = rgb_head->forward(rgb->forward(b.rgb));
      const auto C = d.category_classes;
      auto cat = [&](const Tensor& l) { return l.narrow(1, 0, C); };
      auto room = [&](const Tensor& l) { return l.narrow(1, C, d.room_classes); };
      if (acc) {
        acc[0] = Accuracy(cat(ld), b.category);
        acc[1] = Accuracy(room(ld), b.room);
        acc[2] = Accuracy(cat(lr), b.category);
        acc[3] = Accuracy(room(lr), b.room);
      }
      return SoftCe(cat(ld), b.category) + SoftCe(room(ld), b.room) + SoftCe(cat(lr), b.category) +
             SoftCe(room(lr), b.room);
    };
    const size_t B = static_cast<size_t>(o.batch);
    core::Progress progress("pretrain encoders", (n_train + B - 1) / B * o.epochs, "batches");
    double last = 0;
    for (int epoch = 0; epoch < o.epochs; ++epoch) {
      core::Rng rng(core::DeriveSeed(o.seed, "encoder-pretrain", {static_cast<uint64_t>(epoch)}));
      for (size_t i = train.size(); i > 1; --i) std::swap(train[i - 1], train[rng.UniformInt(0, int64_t(i) - 1)]);
      double sum = 0;
      int batches = 0;
      for (size_t s = 0; s < train.size(); s += B) {
        std::vector<size_t> idx(train.begin() + s, train.begin() + std::min(train.size(), s + B));
        Tensor loss = loss_of(Make(d, idx));
        opt.zero_grad();
        loss.backward();
        opt.step();
        sum += loss.item<double>();
        ++batches;
        if (o.progress) progress.Add();
      }
      last = sum / std::max(1, batches);
    }
    if (o.progress) progress.Finish();
    if (report) {
      report->train_loss = last;
      if (!held.empty()) {
        torch::NoGradGuard ng;
        double acc[4] = {0, 0, 0, 0}, a[4], loss = 0;
        size_t seen = 0;
        for (size_t s = 0; s < held.size(); s += B) {
          std::vector<size_t> idx(held.begin() + s, held.begin() + std::min(held.size(), s + B));
          loss += loss_of(Make(d, idx), a).item<double>() * idx.size();
          for (int k = 0; k < 4; ++k) acc[k] += a[k] * idx.size();
          seen += idx.size();
        }
        report->holdout_loss = loss / seen;
        report->depth_category_accuracy = acc[0] / seen;
        report->depth_room_accuracy = acc[1] / seen;
        report->rgb_category_accuracy = acc[2] / seen;
        report->rgb_room_accuracy = acc[3] / seen;
      }
      report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    Encoders holder(depth, rgb);
    std::ostringstream archive_bytes;
    torch::serialize::OutputArchive archive;
    holder->save(archive);
    archive.save_to(archive_bytes);
    core::ByteWriter w;
    w.Bytes(EncoderArchitecture(c));
    w.Bytes(archive_bytes.str());
    return core::EncodeFrame(kEncodersMagic, kEncodersVersion, w.data());
  } catch (const std::exception& e) {
    return Status::Internal("encoder pretraining: {}", std::string(e.what()).substr(0, 300));
  }
}

}  // namespace law::policy
