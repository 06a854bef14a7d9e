// The report's shared state and formatting, the Reading paragraph, and the file.
#include "tools/experiment_report.h"

#include <algorithm>
#include <filesystem>

#include "common/core/fileio.h"
#include "tools/paper_results.h"

namespace law::tools::experiment {

std::vector<std::string> ReportSplits(const Experiment& x) {
  std::vector<std::string> out = {"val_seen", "val_unseen"};
  bool test = false;
  for (const auto& r : x.runs)
    for (const auto& e : r.evals) test |= e.split == "test";
  if (test) out.push_back("test");
  return out;
}

std::string PrimarySplit(const Experiment& x) { return x.preregistration ? "test" : kPrimarySplit; }

namespace {

namespace fs = std::filesystem;
using core::Result;
using core::Status;

// Paper's LAW pano - goal on a split (Table 1), or NaN.
double PaperDifference(const std::string& split, Metric m) {
  const PaperRow *g = PaperRowOf(kGoal), *p = PaperRowOf(kLawPano);
  const int k = static_cast<int>(m);
  if (split == "val_seen") return p->val_seen[k] - g->val_seen[k];
  if (split == "val_unseen" || split == "test") return p->val_unseen[k] - g->val_unseen[k];  // the paper has no test
  return NAN;
}

std::string Join(const std::vector<std::string>& parts, const std::string& last_sep = " and ") {
  std::string out;
  for (size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) out += i + 1 == parts.size() ? last_sep : ", ";
    out += parts[i];
  }
  return out;
}

}  // namespace

Result<const episodes::Split*> ReportContext::Split(const Dataset& d, const std::string& split) {
  const std::string key = d.name + "/" + split;
  auto it = splits_.find(key);
  if (it == splits_.end()) {
    auto s = episodes::LoadSplit(d.data_dir, split);
    if (!s.ok()) return s.status().WithContext("dataset " + d.name);
    it = splits_.emplace(key, std::make_unique<episodes::Split>(std::move(*s))).first;
  }
  return it->second.get();
}

sim::WorldCache& ReportContext::Worlds(const Dataset& d) {
  auto& w = worlds_[d.name];
  if (!w) w = std::make_unique<sim::WorldCache>((fs::path(d.data_dir) / "scenes").string());
  return *w;
}

Status ReportContext::LoadDerived() {
  if (x_.derived_path.empty() || !fs::is_regular_file(x_.derived_path)) return Status::Ok();
  LAW_ASSIGN_OR_RETURN(std::string text, core::ReadMaybeGzip(x_.derived_path));
  auto j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return Status::Corruption("{}: not a JSON object (the report's derived file)", x_.derived_path);
  derived_in_ = std::move(j);
  return Status::Ok();
}

const nlohmann::json* ReportContext::Cached(const Dataset& d, const std::string& key) const {
  auto ds = derived_in_.find(d.name);
  if (ds == derived_in_.end() || !ds->is_object()) return nullptr;
  auto v = ds->find(key);
  return v == ds->end() ? nullptr : &*v;
}

std::string ReportContext::ImagePath(const std::string& file) const {
  return (fs::path(o_.images_dir) / file).string();
}

std::string ReportContext::ImageLink(const std::string& file, const std::string& alt) const {
  const std::string link = o_.image_prefix.empty() ? file : o_.image_prefix + "/" + file;
  return fmt::format("![{}]({})", alt, link);
}

const Dataset* ReportContext::AblationDataset() const {
  if (!o_.ablation_dataset.empty()) return x_.FindDataset(o_.ablation_dataset);
  if (const Dataset* d = x_.FindDataset("benchmark")) return d;
  return x_.datasets.empty() ? nullptr : &x_.datasets.front();
}

std::string FormatValue(double v, Metric m) {
  if (std::isnan(v)) return "—";
  if (std::isinf(v)) return "∞";
  return LowerIsBetter(m) ? fmt::format("{:.2f}", v) : fmt::format("{:.3f}", v);
}

std::string FormatMean(const eval::MeanInterval& v, Metric m) {
  if (v.n == 0) return "—";
  if (v.n < 2 || !std::isfinite(v.half_width)) return FormatValue(v.mean, m);
  return FormatValue(v.mean, m) + " ± " + FormatValue(v.half_width, m);
}

std::string FormatSigned(double v) { return std::isfinite(v) ? fmt::format("{:+.3f}", v) : "—"; }

std::string Cell(std::string text) {
  std::string out;
  for (char c : text) {
    if (c == '|')
      out += "\\|";
    else if (c == '\n')
      out += ' ';
    else
      out += c;
  }
  return out;
}

std::string SafeFileName(const std::string& s) {
  std::string out = s;
  for (char& c : out)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_')) c = '_';
  return out;
}

std::string SupervisionLabel(const std::string& s) {
  if (s == "law-pano") return "LAW pano";
  if (s == "law-step") return "LAW step";
  if (s.rfind("law-", 0) == 0) return "LAW #" + s.substr(4);
  return s;
}

std::string Episodes(size_t n) { return fmt::format("{} episode{}", n, n == 1 ? "" : "s"); }

std::string ReadingSection(const ReportContext& ctx) {
  std::string md = "## 9. Reading\n\n";
  if (ctx.findings.empty()) {
    md +=
        "There is no paired comparison of LAW pano and goal (section 4), so there is nothing to read against the "
        "paper.\n";
    return md;
  }
  // The primary comparisons first: does LAW pano beat goal where the paper says it does?
  std::vector<std::string> primary;
  std::string primary_ds;
  for (const auto& f : ctx.findings) {
    if (!f.primary) continue;
    primary_ds = f.dataset;
    const auto& d = f.Interval();
    const double paper = PaperDifference(f.split, f.c.metric);
    const char* verdict = f.p_holm >= 0.05 ? "no difference resolved"
                          : d.mean > 0     ? "LAW pano beats goal"
                                           : "goal beats LAW pano";
    primary.push_back(
        fmt::format("{}: {} ({}, 95% interval over seeds, houses and episodes {} to {}, p {:.3g}, Holm-adjusted "
                    "{:.3g}; the paper's gap {})",
                    Label(f.c.metric), verdict, FormatSigned(d.mean), FormatSigned(d.lo), FormatSigned(d.hi), d.p,
                    f.p_holm, FormatSigned(paper)));
  }
  if (!primary.empty())
    md += fmt::format("**Primary comparisons** ({} {}, LAW pano − goal): {}.\n\n", primary_ds, PrimarySplit(ctx.x()),
                      Join(primary, "; "));
  std::map<std::pair<std::string, std::string>, std::vector<const Finding*>> by_split;
  for (const auto& f : ctx.findings) by_split[{f.dataset, f.split}].push_back(&f);
  int outside = 0, agree = 0, paper_inside = 0;
  double paper_lo = INFINITY, paper_hi = -INFINITY;
  for (const auto& [key, fs] : by_split) {
    std::vector<std::string> up, down, noise, covers;
    for (const Finding* f : fs) {
      const auto& d = f->Interval();
      const double paper = PaperDifference(f->split, f->c.metric);
      paper_lo = std::min(paper_lo, paper);
      paper_hi = std::max(paper_hi, paper);
      if (d.lo <= paper && paper <= d.hi) {
        ++paper_inside;
        covers.push_back(Label(f->c.metric));
      }
      const std::string what =
          fmt::format("{} {} (95% CI {} to {}, Holm-adjusted p {:.3g}; paper {})", Label(f->c.metric),
                      FormatSigned(d.mean), FormatSigned(d.lo), FormatSigned(d.hi), f->p_holm, FormatSigned(paper));
      if (f->p_holm < 0.05) {
        ++outside;
        agree += (d.mean > 0) == (paper > 0);
        (d.mean > 0 ? up : down).push_back(what);
      } else {
        noise.push_back(Label(f->c.metric));
      }
    }
    md += fmt::format("- **{}, {}** ({}, paired): ", key.first, key.second,
                      Episodes(static_cast<size_t>(fs.front()->c.difference.n)));
    std::vector<std::string> parts;
    if (!up.empty()) parts.push_back("LAW pano is higher than goal, outside noise, in " + Join(up));
    if (!down.empty()) parts.push_back("LAW pano is lower than goal, outside noise, in " + Join(down));
    if (!noise.empty())
      parts.push_back(fmt::format("the difference{} in {} {} within noise (Holm-adjusted p ≥ 0.05)",
                                  noise.size() > 1 ? "s" : "", Join(noise), noise.size() > 1 ? "are" : "is"));
    parts.push_back(fmt::format("the paper's difference lies inside our interval for {} of {} metrics{}", covers.size(),
                                fs.size(), covers.empty() ? "" : " (" + Join(covers) + ")"));
    md += Join(parts, "; ") + ".\n";
  }
  md += "\n";
  const int n = static_cast<int>(ctx.findings.size());
  if (outside == 0) {
    md += fmt::format(
        "No difference between LAW pano and goal is outside noise here. The paper reports LAW pano ahead of goal on "
        "each of these metrics (Table 1, by {:.2f} to {:.2f}); its difference lies inside our 95% interval in {} of "
        "{} comparisons: there these runs cannot tell the paper's gap from none, elsewhere they rule out a gap as "
        "large as the paper's.\n",
        paper_lo, paper_hi, paper_inside, n);
  } else {
    std::vector<std::string> compared;
    for (Metric m : kCompared) compared.push_back(Label(m));
    md += fmt::format(
        "{} of the {} comparisons are outside noise, and {} of those point the way the paper's do (LAW pano ahead of "
        "goal in {}, Table 1){}. The paper's difference lies inside our 95% interval in {} of {} comparisons.\n",
        outside, n, agree, Join(compared), agree == outside ? "" : "; the others point the other way", paper_inside, n);
  }
  for (const auto& b : ctx.bin_findings) {
    if (b.labels.size() < 2) {
      md += fmt::format(
          "\nOn {} {} the episodes fill one nDTW(shortest, reference) bin only, so the binned comparison (section 5) "
          "says nothing about where the gap lies.\n",
          b.dataset, b.split);
      continue;
    }
    const size_t last = b.labels.size() - 1;
    md += fmt::format(
        "\nBinned by nDTW(shortest, reference) ({} {}, section 5): LAW pano − goal is {} SR / {} nDTW in the lowest "
        "bin {} ({}) and {} SR / {} nDTW in the highest {} ({}). The paper finds LAW's advantage "
        "largest on the low-nDTW episodes (where the described route departs from the shortest one); here the "
        "nDTW gap is {} in the lowest bin than in the highest.\n",
        b.dataset, b.split, FormatSigned(b.sr_diff[0]), FormatSigned(b.ndtw_diff[0]), b.labels[0],
        Episodes(b.episodes[0]), FormatSigned(b.sr_diff[last]), FormatSigned(b.ndtw_diff[last]), b.labels[last],
        Episodes(b.episodes[last]), b.ndtw_diff[0] > b.ndtw_diff[last] ? "larger" : "not larger");
  }
  return md;
}

Status WriteReport(const Experiment& x, const ReportOptions& options) {
  std::error_code ec;
  fs::create_directories(options.images_dir, ec);
  if (ec) return Status::IoError("cannot create --images directory '{}': {}", options.images_dir, ec.message());
  if (!options.ablation_dataset.empty() && !x.FindDataset(options.ablation_dataset))
    return Status::InvalidArgument("--ablation-dataset '{}' is not a dataset of {}", options.ablation_dataset,
                                   x.summary_path);
  ReportContext ctx(x, options);
  LAW_RETURN_IF_ERROR(ctx.LoadDerived());
  std::string md = fmt::format("# Experiment report: {}{}\n\n", x.name.empty() ? "(unnamed)" : x.name,
                               x.preset.empty() ? "" : " (preset " + x.preset + ")");
  md += fmt::format(
      "Written by `law experiment-report --summary {}`. Every number below is read from the files that summary.json "
      "names or computed from them; the only constants are the LAW paper's published numbers "
      "(../shared/seed/law-paper.tex, tools/paper_results.h), shown beside ours as \"paper\" (R2R in VLN-CE, "
      "not these datasets).\n\n",
      x.summary_path);
  LAW_ASSIGN_OR_RETURN(std::string preregistered, PreregisteredSection(ctx));
  md += preregistered + "\n" + RunsSection(ctx) + "\n";
  LAW_ASSIGN_OR_RETURN(std::string datasets, DatasetsSection(ctx));
  md += datasets + "\n" + MainTableSection(ctx) + "\n";
  LAW_ASSIGN_OR_RETURN(std::string paired, PairedSection(ctx));
  LAW_ASSIGN_OR_RETURN(std::string binned, BinnedSection(ctx));
  LAW_ASSIGN_OR_RETURN(std::string ablation, AblationSection(ctx));
  LAW_ASSIGN_OR_RETURN(std::string curves, CurvesSection(ctx));
  LAW_ASSIGN_OR_RETURN(std::string examples, ExamplesSection(ctx));
  md += paired + "\n" + binned + "\n" + ablation + "\n" + curves + "\n" + examples + "\n" + ReadingSection(ctx);
  if (!options.write_derived.empty())
    LAW_RETURN_IF_ERROR(core::WriteFileAtomic(options.write_derived, ctx.derived().dump(1) + "\n"));
  return core::WriteFileAtomic(options.out, md);
}

}  // namespace law::tools::experiment
