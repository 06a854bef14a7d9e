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
// The file is fsync'ed before the rename and its directory after it, so once
// this returns the new file survives a power loss. `crash_point`, if given, is
// a CrashPoint reached with half the data in the temporary file (crash tests of
// a write cut short).
Status WriteFileAtomic(const std::string& path, std::string_view data, std::string_view crash_point = {});
// fsync of the directory that holds `path` (after creating or renaming it).
Status SyncDirectoryOf(const std::string& path);
uint32_t Crc32(std::string_view data, uint32_t crc = 0);

// gzip (RFC 1952) through zlib. Decompression accepts gzip or zlib streams and
// fails with Corruption on truncated or damaged input, naming `origin`.
Result<std::string> GzipDecompress(std::string_view data, const std::string& origin);
Result<std::string> GzipCompress(std::string_view data, int level = 6);
// Whole-file helpers: a path ending in .gz is (de)compressed, any other is raw.
Result<std::string> ReadMaybeGzip(const std::string& path);
Status WriteMaybeGzipAtomic(const std::string& path, std::string_view data);

}  // namespace law::core
