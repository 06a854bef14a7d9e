// The LAW paper's published numbers (Raychaudhuri et al., EMNLP 2021;
// ../shared/seed/law-paper.tex), the only numbers `law experiment-report` does
// not read from files. They come from the supplement's full table
// (tab-short-vs-ref-path_full: TL NE OS SR SPL nDTW sDTW WA for every
// supervision), which repeats Table 1 (tab-short-vs-ref-path_short: goal and
// LAW pano, SR SPL nDTW sDTW WA) and Table 2 (tab-sparse-vs-dense-ref-path_short:
// #2, #4, pano, #15, step, SR SPL nDTW sDTW) exactly. R2R in VLN-CE, CMA model.
#pragma once

#include <array>
#include <string_view>

namespace law::tools {

struct PaperRow {
  std::string_view supervision;  // our oracle name
  std::string_view label;        // the paper's
  std::string_view spacing;      // the paper's "distance between waypoints"
  // TL NE OS SR SPL nDTW SDTW WA.
  std::array<double, 8> val_seen;
  std::array<double, 8> val_unseen;
};

inline constexpr PaperRow kPaperRows[] = {
    {"goal",
     "#1 (goal)",
     "10m",
     {9.06, 7.21, 0.44, 0.34, 0.32, 0.54, 0.29, 0.48},
     {8.27, 7.60, 0.36, 0.29, 0.27, 0.50, 0.24, 0.41}},
    {"law-2",
     "#2",
     "5m",
     {9.39, 6.76, 0.47, 0.39, 0.36, 0.57, 0.34, 0.51},
     {8.57, 7.41, 0.39, 0.33, 0.30, 0.52, 0.28, 0.44}},
    {"law-4",
     "#4",
     "2.5m",
     {9.08, 6.94, 0.47, 0.35, 0.33, 0.54, 0.30, 0.49},
     {8.57, 7.01, 0.41, 0.34, 0.31, 0.53, 0.29, 0.44}},
    {"law-pano",
     "pano",
     "2m",
     {9.34, 6.35, 0.49, 0.40, 0.37, 0.58, 0.35, 0.56},
     {8.89, 6.83, 0.44, 0.35, 0.31, 0.54, 0.29, 0.47}},
    {"law-15",
     "#15",
     "0.6m",
     {9.51, 7.16, 0.45, 0.34, 0.32, 0.54, 0.29, 0.50},
     {8.71, 7.05, 0.41, 0.33, 0.30, 0.52, 0.28, 0.44}},
    {"law-step",
     "step",
     "0.25m",
     {9.76, 6.35, 0.49, 0.37, 0.35, 0.57, 0.32, 0.50},
     {9.06, 6.81, 0.40, 0.32, 0.30, 0.53, 0.27, 0.44}},
};

// The paper's row for a supervision, or null.
const PaperRow* PaperRowOf(std::string_view supervision);

}  // namespace law::tools
