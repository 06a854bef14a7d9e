#include "tests/fuzz/json_substitute.h"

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
  unsigned long n = 0, k = 0;
  if (in.empty() || in[0] != '#' || std::sscanf(std::string(in.substr(0, 48)).c_str(), "#%lu %lu", &n, &k) != 2)
    return std::string(in);
  const size_t eol = in.find('\n');
  if (eol == std::string_view::npos) return std::string(in);
  json j = json::parse(in.substr(eol + 1), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return std::string(in.substr(eol + 1));
  size_t index = n % CountValues(j);
  ReplaceValue(j, index, json::parse(kSubstitutes[k % std::size(kSubstitutes)]));
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace law::fuzz
