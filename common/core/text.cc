#include "common/core/text.h"

#include <fmt/format.h>
#include <utf8.h>

namespace law::core {

bool IsValidUtf8(std::string_view s) { return utf8::is_valid(s.begin(), s.end()); }

std::string Printable(std::string_view s, size_t max_bytes) {
  std::string out;
  const auto end = s.begin() + static_cast<std::ptrdiff_t>(std::min(s.size(), max_bytes));
  for (auto it = s.begin(); it != end;) {
    const auto bad = utf8::find_invalid(it, end);
    for (; it != bad; ++it) {
      const unsigned char c = static_cast<unsigned char>(*it);
      if (c < 0x20 || c == 0x7f)
        out += fmt::format("\\x{:02x}", c);
      else
        out += *it;
    }
    if (it != end) out += fmt::format("\\x{:02x}", static_cast<unsigned char>(*it++));
  }
  if (s.size() > max_bytes) out += "...";
  return out;
}

std::string CheckText(std::string_view what, std::string_view s, size_t max_bytes) {
  if (s.size() > max_bytes) return fmt::format("{} of {} bytes is longer than {}", what, s.size(), max_bytes);
  const auto bad = utf8::find_invalid(s.begin(), s.end());
  if (bad != s.end())
    return fmt::format("{} '{}' is not valid UTF-8 (byte {}: 0x{:02x})", what, Printable(s), bad - s.begin(),
                       static_cast<unsigned char>(*bad));
  return {};
}

}  // namespace law::core
