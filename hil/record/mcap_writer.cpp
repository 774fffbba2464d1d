// Record layouts follow the MCAP specification: every record is opcode (uint8), content length
// (uint64) and content; integers are little-endian; a string is a uint32 byte length and UTF-8
// bytes; "bytes" inside a record is a uint32 length and the bytes (Schema.data) or the rest of
// the record (Message.data); an array or a map is a uint32 *byte* length and its entries.
#include "hil/record/mcap_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace hil::record {

namespace {

// The opcodes of the records this writer emits (MCAP spec, "Records").
constexpr std::uint8_t kOpHeader = 0x01;
constexpr std::uint8_t kOpFooter = 0x02;
constexpr std::uint8_t kOpSchema = 0x03;
constexpr std::uint8_t kOpChannel = 0x04;
constexpr std::uint8_t kOpMessage = 0x05;
constexpr std::uint8_t kOpChunk = 0x06;
constexpr std::uint8_t kOpMessageIndex = 0x07;
constexpr std::uint8_t kOpChunkIndex = 0x08;
constexpr std::uint8_t kOpAttachment = 0x09;
constexpr std::uint8_t kOpAttachmentIndex = 0x0A;
constexpr std::uint8_t kOpStatistics = 0x0B;
constexpr std::uint8_t kOpSummaryOffset = 0x0E;
constexpr std::uint8_t kOpDataEnd = 0x0F;

constexpr std::array<std::uint8_t, 8> kMagic{0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

// Message content before its data: channel_id u16, sequence u32, log_time u64, publish_time u64.
constexpr std::size_t kMessageFixed = 2 + 4 + 8 + 8;

// Tables of the reflected CRC-32 (polynomial 0xEDB88320), built at compile time. Table 0 is the
// classic byte-at-a-time table; table k advances a byte's contribution by k more zero bytes, so
// eight bytes can be folded in per step ("slicing by 8"): the CRC runs over every byte written
// twice (chunk CRC, data-section CRC), and byte-at-a-time was most of the recorder's cost.
using CrcTables = std::array<std::array<std::uint32_t, 256>, 8>;
constexpr CrcTables makeCrcTables() {
  CrcTables t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) {
      c = (c & 1U) != 0 ? 0xEDB88320U ^ (c >> 1U) : c >> 1U;
    }
    t[0][i] = c;
  }
  for (std::size_t k = 1; k < 8; ++k) {
    for (std::size_t i = 0; i < 256; ++i) {
      t[k][i] = (t[k - 1][i] >> 8U) ^ t[0][t[k - 1][i] & 0xFFU];
    }
  }
  return t;
}
constexpr CrcTables kCrc = makeCrcTables();

// Little-endian appenders: written with shifts so the output does not depend on the host's
// byte order.
void putU8(std::vector<std::uint8_t>& out, std::uint8_t v) { out.push_back(v); }
void putU16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v));
  out.push_back(static_cast<std::uint8_t>(v >> 8U));
}
void putU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (unsigned s = 0; s < 32; s += 8) out.push_back(static_cast<std::uint8_t>(v >> s));
}
void putU64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  for (unsigned s = 0; s < 64; s += 8) out.push_back(static_cast<std::uint8_t>(v >> s));
}
void putString(std::vector<std::uint8_t>& out, std::string_view s) {
  putU32(out, static_cast<std::uint32_t>(s.size()));
  out.insert(out.end(), s.begin(), s.end());
}
// Overwrites 8 bytes at `at` (a length field reserved before the content was known).
void patchU64(std::vector<std::uint8_t>& out, std::size_t at, std::uint64_t v) {
  for (unsigned i = 0; i < 8; ++i) out[at + i] = static_cast<std::uint8_t>(v >> (8U * i));
}
void patchU32(std::vector<std::uint8_t>& out, std::size_t at, std::uint32_t v) {
  for (unsigned i = 0; i < 4; ++i) out[at + i] = static_cast<std::uint8_t>(v >> (8U * i));
}

// Starts a record: opcode and a placeholder length; returns where the content begins.
std::size_t beginRecord(std::vector<std::uint8_t>& out, std::uint8_t opcode) {
  putU8(out, opcode);
  putU64(out, 0);
  return out.size();
}
void endRecord(std::vector<std::uint8_t>& out, std::size_t content_start) {
  patchU64(out, content_start - 8, out.size() - content_start);
}

void appendSchemaRecord(std::vector<std::uint8_t>& out, std::uint16_t id, std::string_view name,
                        std::string_view encoding, std::string_view data) {
  const std::size_t c = beginRecord(out, kOpSchema);
  putU16(out, id);
  putString(out, name);
  putString(out, encoding);
  putString(out, data);  // bytes with a uint32 length: same shape as a string
  endRecord(out, c);
}

void appendChannelRecord(std::vector<std::uint8_t>& out, std::uint16_t id, std::uint16_t schema_id,
                         std::string_view topic, std::string_view encoding,
                         const std::vector<std::pair<std::string, std::string>>& metadata) {
  const std::size_t c = beginRecord(out, kOpChannel);
  putU16(out, id);
  putU16(out, schema_id);
  putString(out, topic);
  putString(out, encoding);
  const std::size_t map_len = out.size();
  putU32(out, 0);
  for (const auto& [key, value] : metadata) {
    putString(out, key);
    putString(out, value);
  }
  patchU32(out, map_len, static_cast<std::uint32_t>(out.size() - map_len - 4));
  endRecord(out, c);
}

std::string errnoText() { return std::strerror(errno); }

}  // namespace

// ---------------------------------------------------------------------------------------- CRC

void Crc32::update(const std::uint8_t* data, std::size_t size) noexcept {
  std::uint32_t c = state_;
  while (size >= 8) {
    const std::uint32_t lo = c ^ (std::uint32_t{data[0]} | std::uint32_t{data[1]} << 8U |
                                  std::uint32_t{data[2]} << 16U | std::uint32_t{data[3]} << 24U);
    const std::uint32_t hi = std::uint32_t{data[4]} | std::uint32_t{data[5]} << 8U |
                             std::uint32_t{data[6]} << 16U | std::uint32_t{data[7]} << 24U;
    c = kCrc[7][lo & 0xFFU] ^ kCrc[6][(lo >> 8U) & 0xFFU] ^ kCrc[5][(lo >> 16U) & 0xFFU] ^
        kCrc[4][lo >> 24U] ^ kCrc[3][hi & 0xFFU] ^ kCrc[2][(hi >> 8U) & 0xFFU] ^
        kCrc[1][(hi >> 16U) & 0xFFU] ^ kCrc[0][hi >> 24U];
    data += 8;
    size -= 8;
  }
  for (std::size_t i = 0; i < size; ++i) {
    c = kCrc[0][(c ^ data[i]) & 0xFFU] ^ (c >> 8U);
  }
  state_ = c;
}

std::uint32_t crc32(std::span<const std::uint8_t> data) noexcept {
  Crc32 crc;
  crc.update(data);
  return crc.value();
}

std::uint32_t crc32(std::string_view data) noexcept {
  Crc32 crc;
  // Bytes of a string_view viewed as unsigned char: permitted aliasing.
  crc.update(reinterpret_cast<const std::uint8_t*>(data.data()), data.size());
  return crc.value();
}

// -------------------------------------------------------------------------------------- sinks

FileSink::FileSink(const std::string& path) : path_(path), buffer_(64U * 1024U) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw std::runtime_error("cannot open recording '" + path + "' for writing: " + errnoText());
  }
}

FileSink::~FileSink() {
  if (fd_ >= 0) (void)close();
}

bool FileSink::writeAll(const std::uint8_t* data, std::size_t size) noexcept {
  while (size > 0) {
    const ssize_t n = ::write(fd_, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;  // a signal (SIGINT to stop the run) is not a write error
      try {
        error_ = "write to '" + path_ + "' failed: " + errnoText();
      } catch (...) {}
      return false;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

bool FileSink::write(const std::uint8_t* data, std::size_t size) noexcept {
  if (fd_ < 0) return false;
  if (used_ + size > buffer_.size()) {
    if (!flush()) return false;
    if (size >= buffer_.size()) return writeAll(data, size);  // a whole chunk: no copy
  }
  std::memcpy(buffer_.data() + used_, data, size);
  used_ += size;
  return true;
}

bool FileSink::flush() noexcept {
  if (fd_ < 0) return false;
  const bool ok = writeAll(buffer_.data(), used_);
  used_ = 0;
  return ok;
}

bool FileSink::close() noexcept {
  if (fd_ < 0) return false;
  bool ok = flush();
  if (::close(fd_) != 0 && ok) {
    try {
      error_ = "closing '" + path_ + "' failed: " + errnoText();
    } catch (...) {}
    ok = false;
  }
  fd_ = -1;
  return ok;
}

bool MemorySink::write(const std::uint8_t* data, std::size_t size) noexcept {
  try {
    bytes_.insert(bytes_.end(), data, data + size);
    return true;
  } catch (const std::exception& e) {
    error_ = e.what();
    return false;
  }
}

// ------------------------------------------------------------------------------------- writer

McapWriter::McapWriter(std::unique_ptr<ByteSink> sink, McapWriterOptions options)
    : sink_(std::move(sink)), options_(std::move(options)) {
  if (!sink_) throw std::invalid_argument("McapWriter: null sink");
  if (options_.chunk_size == 0) throw std::invalid_argument("McapWriter: chunk_size must be > 0");
  if (options_.chunk_duration_ns == 0) {
    throw std::invalid_argument("McapWriter: chunk_duration_ns must be > 0");
  }
  // The chunk buffer is allocated once, with room for one more message of moderate size past
  // the threshold, so the steady-state write path does not allocate.
  chunk_.reserve(options_.chunk_size + 64U * 1024U);
  scratch_.reserve(4096);

  scratch_.assign(kMagic.begin(), kMagic.end());
  const std::size_t c = beginRecord(scratch_, kOpHeader);
  putString(scratch_, options_.profile);
  putString(scratch_, options_.library);
  endRecord(scratch_, c);
  if (!emit(scratch_) || !sink_->flush()) {
    throw std::runtime_error("McapWriter: cannot write the header: " + sink_->error());
  }
}

std::unique_ptr<McapWriter> McapWriter::toFile(const std::string& path, McapWriterOptions options) {
  return std::make_unique<McapWriter>(std::make_unique<FileSink>(path), std::move(options));
}

McapWriter::~McapWriter() { (void)close(); }

void McapWriter::fail(std::string message) noexcept {
  if (error_.empty()) error_ = std::move(message);
}

void McapWriter::requireOpen(const char* what) const {
  if (closed_) throw std::logic_error(std::string("McapWriter: ") + what + " after close()");
}

bool McapWriter::emit(const std::uint8_t* data, std::size_t size) noexcept {
  if (!sink_->write(data, size)) {
    try {
      fail("McapWriter: " + sink_->error());
    } catch (...) {}
    return false;
  }
  if (in_data_section_) data_crc_.update(data, size);
  position_ += size;
  return true;
}

std::uint16_t McapWriter::addSchema(std::string_view name, std::string_view encoding,
                                    std::string_view data) {
  requireOpen("addSchema");
  if (name.empty()) throw std::invalid_argument("McapWriter: schema name is empty");
  if (encoding.empty()) {
    throw std::invalid_argument("McapWriter: schema '" + std::string(name) + "' has no encoding");
  }
  if (schemas_.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw std::length_error("McapWriter: more than 65535 schemas");
  }
  const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);
  schemas_.push_back({std::string(name), std::string(encoding), std::string(data)});
  scratch_.clear();
  appendSchemaRecord(scratch_, id, name, encoding, data);
  if (!emit(scratch_)) throw std::runtime_error(error_);
  return id;
}

std::uint16_t McapWriter::addChannel(
    std::uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
    const std::vector<std::pair<std::string, std::string>>& metadata) {
  requireOpen("addChannel");
  if (schema_id > schemas_.size()) {
    throw std::invalid_argument("McapWriter: channel '" + std::string(topic) +
                                "' refers to unknown schema " + std::to_string(schema_id));
  }
  if (topic.empty()) throw std::invalid_argument("McapWriter: channel topic is empty");
  if (message_encoding.empty()) {
    throw std::invalid_argument("McapWriter: channel '" + std::string(topic) +
                                "' has no message encoding");
  }
  for (const Channel& ch : channels_) {
    if (ch.topic == topic) {
      throw std::invalid_argument("McapWriter: channel '" + std::string(topic) + "' added twice");
    }
  }
  if (channels_.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw std::length_error("McapWriter: more than 65535 channels");
  }
  const auto id = static_cast<std::uint16_t>(channels_.size() + 1);
  Channel ch{schema_id, std::string(topic), std::string(message_encoding), metadata, 0, 0, {}};
  ch.index.reserve(1024);
  channels_.push_back(std::move(ch));
  scratch_.clear();
  appendChannelRecord(scratch_, id, schema_id, topic, message_encoding, metadata);
  if (!emit(scratch_)) throw std::runtime_error(error_);
  return id;
}

void McapWriter::addAttachment(std::string_view name, std::string_view media_type,
                               std::string_view data, std::uint64_t log_time_ns,
                               std::uint64_t create_time_ns) {
  requireOpen("addAttachment");
  if (name.empty()) throw std::invalid_argument("McapWriter: attachment name is empty");
  // Attachment: log_time u64, create_time u64, name string, media_type string, data (uint64
  // length + bytes), crc u32 of every field before it.
  scratch_.clear();
  const std::size_t c = beginRecord(scratch_, kOpAttachment);
  putU64(scratch_, log_time_ns);
  putU64(scratch_, create_time_ns);
  putString(scratch_, name);
  putString(scratch_, media_type);
  putU64(scratch_, data.size());
  scratch_.insert(scratch_.end(), data.begin(), data.end());
  putU32(scratch_, crc32(std::span<const std::uint8_t>(scratch_).subspan(c)));
  endRecord(scratch_, c);
  AttachmentIndex index{
      position_,         scratch_.size(),        log_time_ns, create_time_ns, data.size(),
      std::string(name), std::string(media_type)};
  if (!emit(scratch_)) throw std::runtime_error(error_);
  attachment_indexes_.push_back(std::move(index));
}

bool McapWriter::write(std::uint16_t channel_id, std::uint64_t log_time_ns,
                       std::uint64_t publish_time_ns, std::string_view data) noexcept {
  return write(channel_id, log_time_ns, publish_time_ns,
               std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(data.data()),
                                             data.size()));
}

bool McapWriter::write(std::uint16_t channel_id, std::uint64_t log_time_ns,
                       std::uint64_t publish_time_ns, std::span<const std::uint8_t> data) noexcept {
  if (closed_) {
    fail("McapWriter: write after close()");
    return false;
  }
  if (!ok()) return false;
  if (channel_id == 0 || channel_id > channels_.size()) {
    try {
      fail("McapWriter: write to unknown channel " + std::to_string(channel_id));
    } catch (...) {}
    return false;
  }
  // Age first: a message a chunk duration or more after the open chunk's first message starts a
  // new chunk, so chunks cover [t0, t0 + duration) and messages of equal time stay together.
  if (chunk_messages_ > 0 && log_time_ns >= chunk_start_ &&
      log_time_ns - chunk_start_ >= options_.chunk_duration_ns) {
    if (!writeChunk()) return false;
  }
  Channel& ch = channels_[channel_id - 1U];
  const std::size_t offset = chunk_.size();
  try {
    putU8(chunk_, kOpMessage);
    putU64(chunk_, kMessageFixed + data.size());
    putU16(chunk_, channel_id);
    putU32(chunk_, ch.sequence);
    putU64(chunk_, log_time_ns);
    putU64(chunk_, publish_time_ns);
    chunk_.insert(chunk_.end(), data.begin(), data.end());
    ch.index.emplace_back(log_time_ns, offset);
  } catch (const std::exception& e) {
    // Out of memory for an oversized message: drop its partial bytes so the chunk still holds
    // only whole messages, and close() can still write it.
    chunk_.resize(offset);
    fail(std::string("McapWriter: ") + e.what());
    return false;
  }
  ++ch.sequence;
  ++ch.message_count;

  if (chunk_messages_ == 0) {
    chunk_start_ = chunk_end_ = log_time_ns;
  } else {
    chunk_start_ = std::min(chunk_start_, log_time_ns);
    chunk_end_ = std::max(chunk_end_, log_time_ns);
  }
  ++chunk_messages_;
  if (message_count_ == 0) {
    message_start_ = message_end_ = log_time_ns;
  } else {
    message_start_ = std::min(message_start_, log_time_ns);
    message_end_ = std::max(message_end_, log_time_ns);
  }
  ++message_count_;

  if (chunk_.size() >= options_.chunk_size) return writeChunk();
  return true;
}

bool McapWriter::flushChunk() noexcept {
  if (closed_ || !ok()) return false;
  return writeChunk();
}

bool McapWriter::writeChunk() noexcept {
  if (chunk_messages_ == 0) return true;
  try {
    ChunkIndex index{};
    index.start_time = chunk_start_;
    index.end_time = chunk_end_;
    index.chunk_offset = position_;
    index.records_size = chunk_.size();
    // One allocation per chunk for its index entries (the summary needs them all at close()).
    index.message_index_offsets.reserve(channels_.size());

    // Chunk: message_start_time, message_end_time, uncompressed_size, uncompressed_crc,
    // compression (string), records (uint64 length + bytes).
    constexpr std::string_view kCompression;  // "" = uncompressed
    scratch_.clear();
    const std::size_t c = beginRecord(scratch_, kOpChunk);
    putU64(scratch_, chunk_start_);
    putU64(scratch_, chunk_end_);
    putU64(scratch_, chunk_.size());
    putU32(scratch_, crc32(chunk_));
    putString(scratch_, kCompression);
    putU64(scratch_, chunk_.size());
    patchU64(scratch_, c - 8, scratch_.size() - c + chunk_.size());
    index.chunk_length = scratch_.size() + chunk_.size();
    if (!emit(scratch_) || !emit(chunk_)) return false;

    // One MessageIndex per channel with messages in this chunk, in channel id order:
    // channel_id u16, records array (uint32 byte length) of (log_time u64, offset u64).
    const std::uint64_t indexes_start = position_;
    scratch_.clear();
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      Channel& ch = channels_[i];
      if (ch.index.empty()) continue;
      const auto id = static_cast<std::uint16_t>(i + 1);
      index.message_index_offsets.emplace_back(id, indexes_start + scratch_.size());
      const std::size_t r = beginRecord(scratch_, kOpMessageIndex);
      putU16(scratch_, id);
      putU32(scratch_, static_cast<std::uint32_t>(ch.index.size() * 16U));
      for (const auto& [t, off] : ch.index) {
        putU64(scratch_, t);
        putU64(scratch_, off);
      }
      endRecord(scratch_, r);
      ch.index.clear();  // keeps its capacity: no allocation in the next chunk
    }
    index.message_index_length = scratch_.size();
    if (!emit(scratch_)) return false;
    chunk_indexes_.push_back(std::move(index));
  } catch (const std::exception& e) {
    fail(std::string("McapWriter: ") + e.what());
    return false;
  }
  chunk_.clear();
  chunk_messages_ = 0;
  // Every complete chunk reaches the operating system at once: a crash loses only the open one.
  if (!sink_->flush()) {
    try {
      fail("McapWriter: " + sink_->error());
    } catch (...) {}
    return false;
  }
  return true;
}

bool McapWriter::writeSummary() noexcept {
  try {
    // DataEnd: data_section_crc of every byte before this record.
    scratch_.clear();
    std::size_t c = beginRecord(scratch_, kOpDataEnd);
    putU32(scratch_, data_crc_.value());
    endRecord(scratch_, c);
    if (!emit(scratch_)) return false;
    in_data_section_ = false;

    const std::uint64_t summary_start = position_;
    // The summary is built in memory (its size is small: a few records per channel and one per
    // chunk) so its CRC and the group offsets are computed from the bytes themselves.
    std::vector<std::uint8_t> s;
    struct Group {
      std::uint8_t opcode;
      std::uint64_t start;
      std::uint64_t length;
    };
    std::vector<Group> groups;
    auto group = [&](std::uint8_t opcode, std::size_t begin) {
      if (s.size() > begin) groups.push_back({opcode, summary_start + begin, s.size() - begin});
    };

    std::size_t g = s.size();
    for (std::size_t i = 0; i < schemas_.size(); ++i) {
      appendSchemaRecord(s, static_cast<std::uint16_t>(i + 1), schemas_[i].name,
                         schemas_[i].encoding, schemas_[i].data);
    }
    group(kOpSchema, g);

    g = s.size();
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      const Channel& ch = channels_[i];
      appendChannelRecord(s, static_cast<std::uint16_t>(i + 1), ch.schema_id, ch.topic,
                          ch.message_encoding, ch.metadata);
    }
    group(kOpChannel, g);

    // Statistics: message_count u64, schema_count u16, channel_count u32, attachment_count u32,
    // metadata_count u32, chunk_count u32, message_start_time u64, message_end_time u64,
    // channel_message_counts map<u16, u64>.
    g = s.size();
    c = beginRecord(s, kOpStatistics);
    putU64(s, message_count_);
    putU16(s, static_cast<std::uint16_t>(schemas_.size()));
    putU32(s, static_cast<std::uint32_t>(channels_.size()));
    putU32(s, static_cast<std::uint32_t>(attachment_indexes_.size()));
    putU32(s, 0);
    putU32(s, static_cast<std::uint32_t>(chunk_indexes_.size()));
    putU64(s, message_start_);
    putU64(s, message_end_);
    const std::size_t map_len = s.size();
    putU32(s, 0);
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      if (channels_[i].message_count == 0) continue;
      putU16(s, static_cast<std::uint16_t>(i + 1));
      putU64(s, channels_[i].message_count);
    }
    patchU32(s, map_len, static_cast<std::uint32_t>(s.size() - map_len - 4));
    endRecord(s, c);
    group(kOpStatistics, g);

    // AttachmentIndex: offset, length, log_time, create_time, data_size (u64 each), name,
    // media_type.
    g = s.size();
    for (const AttachmentIndex& ai : attachment_indexes_) {
      c = beginRecord(s, kOpAttachmentIndex);
      putU64(s, ai.offset);
      putU64(s, ai.length);
      putU64(s, ai.log_time);
      putU64(s, ai.create_time);
      putU64(s, ai.data_size);
      putString(s, ai.name);
      putString(s, ai.media_type);
      endRecord(s, c);
    }
    group(kOpAttachmentIndex, g);

    // ChunkIndex: message_start_time, message_end_time, chunk_start_offset, chunk_length,
    // message_index_offsets map<u16, u64>, message_index_length, compression, compressed_size,
    // uncompressed_size.
    g = s.size();
    for (const ChunkIndex& ci : chunk_indexes_) {
      c = beginRecord(s, kOpChunkIndex);
      putU64(s, ci.start_time);
      putU64(s, ci.end_time);
      putU64(s, ci.chunk_offset);
      putU64(s, ci.chunk_length);
      putU32(s, static_cast<std::uint32_t>(ci.message_index_offsets.size() * 10U));
      for (const auto& [id, off] : ci.message_index_offsets) {
        putU16(s, id);
        putU64(s, off);
      }
      putU64(s, ci.message_index_length);
      putString(s, "");
      putU64(s, ci.records_size);
      putU64(s, ci.records_size);
      endRecord(s, c);
    }
    group(kOpChunkIndex, g);

    // SummaryOffset: group_opcode u8, group_start u64, group_length u64.
    const std::uint64_t summary_offset_start = summary_start + s.size();
    for (const Group& gr : groups) {
      c = beginRecord(s, kOpSummaryOffset);
      putU8(s, gr.opcode);
      putU64(s, gr.start);
      putU64(s, gr.length);
      endRecord(s, c);
    }

    // Footer: summary_start u64, summary_offset_start u64, summary_crc u32. The CRC covers the
    // summary, the summary offsets and the footer up to and including summary_offset_start.
    // Its length (8 + 8 + 4) is written up front, not patched: the CRC covers it.
    putU8(s, kOpFooter);
    putU64(s, 20);
    putU64(s, summary_start);
    putU64(s, summary_offset_start);
    putU32(s, crc32(s));
    s.insert(s.end(), kMagic.begin(), kMagic.end());
    return emit(s);
  } catch (const std::exception& e) {
    fail(std::string("McapWriter: ") + e.what());
    return false;
  }
}

bool McapWriter::close() noexcept {
  if (closed_) return close_result_;
  closed_ = true;
  // Even after a failed write the file is finished if the sink still takes bytes, so that what
  // was recorded stays indexed.
  const bool good = writeChunk();
  const bool summary = writeSummary();
  const bool sink_closed = sink_->close();
  if (!sink_closed) {
    try {
      fail("McapWriter: " + sink_->error());
    } catch (...) {}
  }
  close_result_ = good && summary && sink_closed && ok();
  return close_result_;
}

void McapWriter::abandon() noexcept {
  if (closed_) return;
  closed_ = true;
  close_result_ = false;
  (void)sink_->close();
}

McapCounts McapWriter::counts() const noexcept {
  return {message_count_, static_cast<std::uint32_t>(chunk_indexes_.size()), position_};
}

}  // namespace hil::record
