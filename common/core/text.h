// Text that came from somewhere else (a DDS sample, a file): whether it is
// valid UTF-8, and how to put it in a log line or a message safely.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace law::core {

bool IsValidUtf8(std::string_view s);

// `s` fit for a log line or an error message: at most `max_bytes` of it, valid
// UTF-8 kept except control characters, every other byte as \xNN, and "..."
// when cut. The result is always valid UTF-8 (JSON can hold it).
std::string Printable(std::string_view s, size_t max_bytes = 80);

// Empty when `s` is valid UTF-8 of at most `max_bytes` bytes; else what is
// wrong, naming `what` ("split 'val\xff' is not valid UTF-8 (byte 3)").
std::string CheckText(std::string_view what, std::string_view s, size_t max_bytes);

}  // namespace law::core
