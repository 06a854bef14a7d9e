// One binary framing for every file and blob the project writes (trajectory
// records, checkpoints, policy weights, the navmesh cache): little-endian,
// versioned, length-prefixed and CRC-checked, so each reader rejects a foreign,
// newer, truncated or damaged input with one message naming it.
//
//   frame  := magic u32 | version u32 | payload length u64 | crc32(payload) u32
//             | crc32(the 20 bytes before) u32 | payload
//
// The header has its own CRC so a reader can trust the length before reading
// the payload (and a scanner can tell a real header from damaged bytes).
// Payloads that hold several parts use ByteWriter/ByteReader: fixed-width
// little-endian integers and u64-length-prefixed byte strings.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "common/core/status.h"

namespace law::core {

// A four-character tag as a u32 whose little-endian bytes spell it ("LAWT").
constexpr uint32_t FourCC(const char (&s)[5]) {
  return static_cast<uint32_t>(static_cast<uint8_t>(s[0])) | static_cast<uint32_t>(static_cast<uint8_t>(s[1])) << 8 |
         static_cast<uint32_t>(static_cast<uint8_t>(s[2])) << 16 |
         static_cast<uint32_t>(static_cast<uint8_t>(s[3])) << 24;
}
std::string FourCCName(uint32_t tag);  // printable form for messages

inline constexpr size_t kFrameHeaderSize = 24;

struct FrameHeader {
  uint32_t magic = 0;
  uint32_t version = 0;
  uint64_t length = 0;
  uint32_t payload_crc = 0;
};

// Header + payload.
std::string EncodeFrame(uint32_t magic, uint32_t version, std::string_view payload);
// The 24-byte header alone (for writers that send the payload from where it is).
std::string EncodeFrameHeader(uint32_t magic, uint32_t version, std::string_view payload);
// Parses and checks a header (first kFrameHeaderSize bytes of `bytes`): magic,
// header CRC, version in [1, max_version]. Errors are Corruption naming `origin`.
Result<FrameHeader> DecodeFrameHeader(std::string_view bytes, uint32_t magic, uint32_t max_version,
                                      const std::string& origin);
// Checks the payload against the header (length and CRC).
Status CheckFramePayload(const FrameHeader& header, std::string_view payload, const std::string& origin);

struct FrameView {
  uint32_t version = 0;
  std::string_view payload;  // points into the decoded bytes
};
// One whole frame that must fill `bytes` exactly (a file or a blob).
Result<FrameView> DecodeFrame(std::string_view bytes, uint32_t magic, uint32_t max_version, const std::string& origin);

class ByteWriter {
 public:
  void U32(uint32_t v);
  void U64(uint64_t v);
  void Bytes(std::string_view b);  // u64 length, then the bytes
  const std::string& data() const { return out_; }
  std::string Take() { return std::move(out_); }

 private:
  std::string out_;
};

// Reads what ByteWriter wrote; every getter fails with Corruption naming the
// origin and `what` when the input is too short.
class ByteReader {
 public:
  ByteReader(std::string_view data, std::string origin) : data_(data), origin_(std::move(origin)) {}
  Result<uint32_t> U32(const char* what);
  Result<uint64_t> U64(const char* what);
  Result<std::string_view> Bytes(const char* what);
  // Corruption if bytes are left over.
  Status ExpectEnd() const;

 private:
  Status Need(size_t n, const char* what) const;
  std::string_view data_;
  size_t pos_ = 0;
  std::string origin_;
};

}  // namespace law::core
