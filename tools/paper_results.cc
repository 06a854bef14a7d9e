#include "tools/paper_results.h"

namespace law::tools {

const PaperRow* PaperRowOf(std::string_view supervision) {
  for (const auto& r : kPaperRows)
    if (r.supervision == supervision) return &r;
  return nullptr;
}

}  // namespace law::tools
