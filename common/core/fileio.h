// File helpers with Status errors: whole-file reads, atomic writes
// (temporary file, fsync, rename) and CRC32 (zlib).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "common/core/status.h"

namespace law::core {

Result<std::string> ReadFile(const std::string& path);
// Writes `data` to `path` atomically: readers see the old file or the new one, never a mix.
Status WriteFileAtomic(const std::string& path, std::string_view data);
uint32_t Crc32(std::string_view data, uint32_t crc = 0);

}  // namespace law::core
