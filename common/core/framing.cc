#include "common/core/framing.h"

#include <cctype>

#include "common/core/fileio.h"

namespace law::core {
namespace {

void PutLe(std::string& out, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

uint64_t GetLe(std::string_view in, size_t pos, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<uint64_t>(static_cast<uint8_t>(in[pos + i])) << (8 * i);
  return v;
}

}  // namespace

std::string FourCCName(uint32_t tag) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const auto c = static_cast<unsigned char>((tag >> (8 * i)) & 0xff);
    s += std::isprint(c) ? std::string(1, static_cast<char>(c)) : fmt::format("\\x{:02x}", c);
  }
  return s;
}

std::string EncodeFrameHeader(uint32_t magic, uint32_t version, std::string_view payload) {
  std::string out;
  out.reserve(kFrameHeaderSize);
  PutLe(out, magic, 4);
  PutLe(out, version, 4);
  PutLe(out, payload.size(), 8);
  PutLe(out, Crc32(payload), 4);
  PutLe(out, Crc32(out), 4);
  return out;
}

std::string EncodeFrame(uint32_t magic, uint32_t version, std::string_view payload) {
  std::string out = EncodeFrameHeader(magic, version, payload);
  out.append(payload);
  return out;
}

Result<FrameHeader> DecodeFrameHeader(std::string_view bytes, uint32_t magic, uint32_t max_version,
                                      const std::string& origin) {
  if (bytes.size() < kFrameHeaderSize)
    return Status::Corruption("{}: {} bytes, shorter than a {}-byte header (truncated?)", origin, bytes.size(),
                              kFrameHeaderSize);
  FrameHeader h;
  h.magic = static_cast<uint32_t>(GetLe(bytes, 0, 4));
  if (h.magic != magic)
    return Status::Corruption("{}: magic '{}', expected '{}' (not this kind of file?)", origin, FourCCName(h.magic),
                              FourCCName(magic));
  const auto header_crc = static_cast<uint32_t>(GetLe(bytes, 20, 4));
  if (Crc32(bytes.substr(0, 20)) != header_crc) return Status::Corruption("{}: header CRC mismatch (damaged)", origin);
  h.version = static_cast<uint32_t>(GetLe(bytes, 4, 4));
  if (h.version < 1 || h.version > max_version)
    return Status::Corruption("{}: format version {}, this build reads versions 1 to {}", origin, h.version,
                              max_version);
  h.length = GetLe(bytes, 8, 8);
  h.payload_crc = static_cast<uint32_t>(GetLe(bytes, 16, 4));
  return h;
}

Status CheckFramePayload(const FrameHeader& h, std::string_view payload, const std::string& origin) {
  if (payload.size() != h.length)
    return Status::Corruption("{}: header declares {} payload bytes but {} are there (truncated?)", origin, h.length,
                              payload.size());
  if (Crc32(payload) != h.payload_crc) return Status::Corruption("{}: payload CRC mismatch (damaged)", origin);
  return Status::Ok();
}

Result<FrameView> DecodeFrame(std::string_view bytes, uint32_t magic, uint32_t max_version, const std::string& origin) {
  LAW_ASSIGN_OR_RETURN(FrameHeader h, DecodeFrameHeader(bytes, magic, max_version, origin));
  std::string_view payload = bytes.substr(kFrameHeaderSize);
  LAW_RETURN_IF_ERROR(CheckFramePayload(h, payload, origin));
  return FrameView{h.version, payload};
}

void ByteWriter::U32(uint32_t v) { PutLe(out_, v, 4); }
void ByteWriter::U64(uint64_t v) { PutLe(out_, v, 8); }
void ByteWriter::Bytes(std::string_view b) {
  U64(b.size());
  out_.append(b);
}

Status ByteReader::Need(size_t n, const char* what) const {
  if (data_.size() - pos_ < n)
    return Status::Corruption("{}: {} needs {} bytes at offset {} but only {} remain (truncated?)", origin_, what, n,
                              pos_, data_.size() - pos_);
  return Status::Ok();
}

Result<uint32_t> ByteReader::U32(const char* what) {
  LAW_RETURN_IF_ERROR(Need(4, what));
  auto v = static_cast<uint32_t>(GetLe(data_, pos_, 4));
  pos_ += 4;
  return v;
}

Result<uint64_t> ByteReader::U64(const char* what) {
  LAW_RETURN_IF_ERROR(Need(8, what));
  uint64_t v = GetLe(data_, pos_, 8);
  pos_ += 8;
  return v;
}

Result<std::string_view> ByteReader::Bytes(const char* what) {
  LAW_ASSIGN_OR_RETURN(uint64_t n, U64(what));
  if (n > data_.size() - pos_)
    return Status::Corruption("{}: {} declares {} bytes at offset {} but only {} remain (truncated?)", origin_, what, n,
                              pos_, data_.size() - pos_);
  std::string_view v = data_.substr(pos_, n);
  pos_ += n;
  return v;
}

Status ByteReader::ExpectEnd() const {
  if (pos_ != data_.size())
    return Status::Corruption("{}: {} unexpected bytes after the last field", origin_, data_.size() - pos_);
  return Status::Ok();
}

}  // namespace law::core
