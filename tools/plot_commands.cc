// `law plot-run DIR`: PNGs in DIR/plots/ from the metrics a service run wrote
// (DIR/metrics/*.jsonl, DIR/eval.jsonl; schema in docs/ARCHITECTURE.md, "Metrics").
// A missing file or field skips its plot with a message; a malformed line is an error.
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "common/image/plot.h"
#include "common/monitor/metrics_log.h"
#include "tools/commands.h"

namespace law::tools {
namespace {

namespace fs = std::filesystem;
using core::Status;
using Lines = std::vector<nlohmann::json>;

constexpr int kWidth = 900, kHeight = 450;
const image::Rgb kPalette[] = {{40, 80, 230},  {220, 60, 40}, {30, 150, 60},  {150, 60, 190}, {230, 150, 20},
                               {20, 160, 170}, {120, 90, 40}, {230, 90, 170}, {90, 90, 90},   {160, 180, 30}};
const std::pair<const char*, const char*> kEvalMetrics[] = {{"sr", "SR"}, {"spl", "SPL"}, {"ndtw", "nDTW"}};
image::Rgb Colour(size_t i) { return kPalette[i % std::size(kPalette)]; }

// The lines of `path`, or none (and a message) when it does not exist.
core::Result<Lines> ReadIfPresent(const fs::path& path) {
  if (!fs::exists(path)) {
    std::fprintf(stderr, "plot-run: no %s\n", path.c_str());
    return Lines{};
  }
  bool torn = false;
  LAW_ASSIGN_OR_RETURN(Lines lines, monitor::ReadJsonLines(path.string(), &torn));
  if (torn) std::fprintf(stderr, "plot-run: %s: skipped a last line being written\n", path.c_str());
  return lines;
}

// Time axis shared by the metrics plots: seconds since the first line of any
// file, shown in s, min or h by the run's length.
struct TimeAxis {
  double t0 = INFINITY, scale = 1;
  std::string label = "time since start (s)";
};

TimeAxis MakeTimeAxis(const std::vector<const Lines*>& files) {
  TimeAxis axis;
  double t1 = -INFINITY;
  for (const Lines* lines : files)
    for (const auto& j : *lines)
      if (j.contains("t") && j["t"].is_number()) {
        axis.t0 = std::min(axis.t0, j["t"].get<double>());
        t1 = std::max(t1, j["t"].get<double>());
      }
  if (t1 - axis.t0 > 3 * 3600) {
    axis.scale = 3600;
    axis.label = "time since start (h)";
  } else if (t1 - axis.t0 > 600) {
    axis.scale = 60;
    axis.label = "time since start (min)";
  }
  return axis;
}

// `field` against `x_field` over the lines that hold both as numbers.
image::Series Column(const Lines& lines, const std::string& x_field, const std::string& field, std::string name,
                     image::Rgb colour, double x0 = 0, double x_scale = 1) {
  image::Series s{std::move(name), {}, colour};
  for (const auto& j : lines) {
    auto x = j.find(x_field), y = j.find(field);
    if (x == j.end() || y == j.end() || !x->is_number() || !y->is_number()) continue;
    s.x.push_back((x->get<double>() - x0) / x_scale);
    s.y.push_back(y->get<double>());
  }
  return s;
}

// Writes `name` from the series that hold values, or says why it is skipped.
Status Plot(const fs::path& plots, const std::string& name, const std::string& title, const std::string& x_label,
            std::vector<image::Series> series, const std::string& wanted, const std::vector<image::XMark>& marks = {}) {
  std::erase_if(series, [](const image::Series& s) { return s.y.empty(); });
  if (series.empty()) {
    std::fprintf(stderr, "plot-run: skipped %s: no %s values\n", name.c_str(), wanted.c_str());
    return Status::Ok();
  }
  const std::string path = (plots / name).string();
  LAW_RETURN_IF_ERROR(image::PlotLines(path, title, x_label, series, kWidth, kHeight, marks));
  std::printf("wrote %s\n", path.c_str());
  return Status::Ok();
}

// Actor files by numeric id: DIR/metrics/actor-<id>.jsonl.
std::map<int, fs::path> ActorFiles(const fs::path& metrics) {
  std::map<int, fs::path> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(metrics, ec)) {
    const std::string name = entry.path().filename().string();
    int id = 0;
    if (std::sscanf(name.c_str(), "actor-%d", &id) == 1 && name == fmt::format("actor-{}.jsonl", id))
      files[id] = entry.path();
  }
  return files;
}

Status RunPlotRun(const std::string& dir) {
  if (!fs::is_directory(dir)) return Status::NotFound("'{}' is not a directory", dir);
  const fs::path metrics = fs::path(dir) / "metrics", plots = fs::path(dir) / "plots";

  LAW_ASSIGN_OR_RETURN(Lines learner, ReadIfPresent(metrics / "learner.jsonl"));
  std::map<int, Lines> actors;
  for (const auto& [id, path] : ActorFiles(metrics)) {
    LAW_ASSIGN_OR_RETURN(actors[id], ReadIfPresent(path));
  }
  if (actors.empty()) std::fprintf(stderr, "plot-run: no %s/actor-<id>.jsonl\n", metrics.c_str());
  LAW_ASSIGN_OR_RETURN(Lines eval, ReadIfPresent(fs::path(dir) / "eval.jsonl"));

  std::error_code ec;
  fs::create_directories(plots, ec);
  if (ec) return Status::IoError("cannot create '{}': {}", plots.string(), ec.message());

  std::vector<const Lines*> timed = {&learner};
  for (const auto& [id, lines] : actors) timed.push_back(&lines);
  const TimeAxis time = MakeTimeAxis(timed);
  auto over_time = [&](const Lines& lines, const std::string& field, std::string name, image::Rgb colour) {
    return Column(lines, "t", field, std::move(name), colour, time.t0, time.scale);
  };

  std::vector<image::Series> throughput;
  for (const auto& [id, lines] : actors)
    throughput.push_back(over_time(lines, "steps_per_s", fmt::format("actor {}", id), Colour(throughput.size())));
  throughput.push_back(over_time(learner, "ingest_steps_per_s", "learner ingest", Colour(throughput.size())));
  throughput.push_back(over_time(learner, "train_samples_per_s", "train samples/s", Colour(throughput.size())));
  throughput.back().right_axis = true;
  LAW_RETURN_IF_ERROR(Plot(plots, "throughput.png", "throughput (steps/s; train samples/s on the right)", time.label,
                           std::move(throughput), "steps_per_s, ingest_steps_per_s or train_samples_per_s"));

  // Where each DAgger iteration begins: the first line of the learner's with it.
  std::vector<image::XMark> iterations;
  {
    const image::Series it = over_time(learner, "iteration", "iteration", Colour(0));
    for (size_t i = 0; i < it.y.size(); ++i)
      if (i == 0 || it.y[i] != it.y[i - 1]) iterations.push_back({it.x[i], fmt::format("it {:.0f}", it.y[i])});
  }
  // The loss: the learner's raw values faint (in its training phases, from the
  // first step; before it the field is 0), their exponential moving average over
  // about 20 lines on top, and each iteration's training accuracy (RUN/train_log.jsonl) at its end.
  Lines training;  // the lines of the training phases (between them the field keeps the last step's loss)
  for (const auto& j : learner)
    if (auto ph = j.find("phase"); ph == j.end() || !ph->is_string() || ph->get<std::string>() == "train")
      training.push_back(j);
  image::Series raw = over_time(training, "loss", "loss", {235, 170, 160});
  size_t first = 0;
  while (first < raw.y.size() && !(raw.y[first] > 0)) ++first;
  raw.x.erase(raw.x.begin(), raw.x.begin() + static_cast<std::ptrdiff_t>(first));
  raw.y.erase(raw.y.begin(), raw.y.begin() + static_cast<std::ptrdiff_t>(first));
  raw.thickness = 1;
  raw.markers = false;
  raw.in_legend = false;
  image::Series smooth{"loss (moving average)", {}, Colour(1), raw.x};
  smooth.markers = false;
  double ema = NAN;
  for (double v : raw.y) smooth.y.push_back(ema = std::isnan(ema) ? v : ema + (v - ema) / 20);
  LAW_ASSIGN_OR_RETURN(Lines train_log, ReadIfPresent(fs::path(dir) / "train_log.jsonl"));
  image::Series accuracy{"training accuracy per iteration", {}, Colour(0)};
  accuracy.right_axis = true;
  for (const auto& j : train_log) {
    auto it = j.find("iteration"), acc = j.find("accuracy");
    if (it == j.end() || acc == j.end() || !it->is_number() || !acc->is_number()) continue;
    // Its end: where the next iteration begins (the iteration field moves on when it is published).
    for (const auto& m : iterations)
      if (m.label == fmt::format("it {}", it->get<int64_t>() + 1)) {
        accuracy.x.push_back(m.x);
        accuracy.y.push_back(acc->get<double>());
      }
  }
  LAW_RETURN_IF_ERROR(Plot(plots, "loss.png", "training loss (accuracy on the right)", time.label,
                           {std::move(raw), std::move(smooth), std::move(accuracy)}, "learner loss", iterations));

  image::Series beta = over_time(learner, "beta", "beta", Colour(1));
  beta.right_axis = true;
  LAW_RETURN_IF_ERROR(Plot(plots, "iteration.png", "DAgger iteration and beta", time.label,
                           {over_time(learner, "iteration", "iteration", Colour(0)), std::move(beta)},
                           "learner iteration or beta", iterations));

  std::map<std::string, Lines> by_split;
  for (const auto& j : eval) {
    auto split = j.find("split");
    by_split[split != j.end() && split->is_string() ? split->get<std::string>() : "?"].push_back(j);
  }
  std::vector<image::Series> validation;
  for (const auto& [split, lines] : by_split)
    for (const auto& [field, label] : kEvalMetrics) {
      const std::string name = by_split.size() > 1 ? fmt::format("{} {}", label, split) : label;
      validation.push_back(Column(lines, "policy_version", field, name, Colour(validation.size())));
    }
  return Plot(plots, "eval.png", "validation per weights version", "policy version", std::move(validation),
              "eval.jsonl sr, spl or ndtw");
}

}  // namespace

void RegisterPlotCommands(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("plot-run", "PNGs of a service run's metrics in DIR/plots/");
  cmd->add_option("DIR", *dir, "run directory (reads DIR/metrics/*.jsonl and DIR/eval.jsonl)")->required();
  cmd->callback([dir] { Finish(RunPlotRun(*dir)); });
}

}  // namespace law::tools
