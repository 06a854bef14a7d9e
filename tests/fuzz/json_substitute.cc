#include "tests/fuzz/json_substitute.h"

#include <cinttypes>
#include <cstdio>
#include <iterator>
#include <nlohmann/json.hpp>

namespace law::fuzz {
namespace {

using json = nlohmann::json;

const char* const kSubstitutes[] = {"null",
                                    "true",
                                    "0",
                                    "-1",
                                    "2147483648",
                                    "-9223372036854775809",
                                    "18446744073709551615",
                                    "1e300",
                                    "-1e-320",
                                    "0.5",
                                    "\"\"",
                                    "\"x\"",
                                    "[]",
                                    "{}",
                                    "[0, 0, 0]",
                                    "[[0, 0, 0]]",
                                    "[{}]",
                                    "{\"text\": 1}"};

size_t CountValues(const json& j) {
  size_t n = 1;
  if (j.is_structured())
    for (const auto& c : j) n += CountValues(c);
  return n;
}

bool ReplaceValue(json& j, size_t& n, const json& with) {
  if (n-- == 0) {
    j = with;
    return true;
  }
  if (j.is_structured())
    for (auto& c : j)
      if (ReplaceValue(c, n, with)) return true;
  return false;
}

}  // namespace

std::string SubstituteJsonValue(std::string_view in) {
  if (in.empty() || in[0] != '#') return std::string(in);
  const size_t eol = in.find('\n');
  if (eol == std::string_view::npos) return std::string(in);
  const std::string_view rest = in.substr(eol + 1);
  uint64_t n = 0, k = 0;
  if (eol == 1) {  // "#": value and substitute from a hash of the rest (FNV-1a)
    uint64_t h = 1469598103934665603ull;
    for (unsigned char c : rest) h = (h ^ c) * 1099511628211ull;
    n = h & 0xffffffff;
    k = h >> 32;
  } else if (std::sscanf(std::string(in.substr(0, eol)).c_str(), "#%" SCNu64 " %" SCNu64, &n, &k) != 2) {
    return std::string(in);
  }
  json j = json::parse(rest, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return std::string(rest);
  size_t index = n % CountValues(j);
  ReplaceValue(j, index, json::parse(kSubstitutes[k % std::size(kSubstitutes)]));
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace law::fuzz
