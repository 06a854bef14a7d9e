// Structure-aware mutation for the JSON readers. Byte mutations rarely turn valid JSON
// into valid JSON of another shape (a string where a number was), which is where
// nlohmann::json readers go wrong (get<T>() throws, a float overflows), so an input may
// start with a line "#N K" or "#": the rest is parsed, its N-th value (pre-order,
// modulo the number of values) replaced by the K-th substitute (a value of another type
// or range: null, a bool, int64 and uint64 limits, 1e300, strings, arrays, objects), and
// the document written back. With "#" alone, N and K come from a hash of the rest, so
// every mutation of it tries another value and substitute (a digit of N is one byte
// among thousands for the mutator; a hash moves with every byte). Any other input is
// returned as it is (and a rest that is not JSON as the rest alone).
#pragma once

#include <string>
#include <string_view>

namespace law::fuzz {

std::string SubstituteJsonValue(std::string_view input);

}  // namespace law::fuzz
