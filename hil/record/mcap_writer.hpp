// A small MCAP writer, written from the MCAP specification (format version 0, magic
// "\x89MCAP0\r\n"). No MCAP library is packaged for Debian, so the bench carries its own; it is
// tested against the format's official reader (@mcap/core, tests/mcap/check.mjs).
//
// File layout this writer produces:
//
//   Magic
//   Header                       profile, library
//   Schema / Channel             at top level, written the moment they are added (so they always
//                                precede the chunks that use them, and a streaming reader of a
//                                file cut short still knows every channel it meets)
//   Chunk, MessageIndex...       one chunk per `chunk_size` bytes or `chunk_duration_ns` of log
//                                time, whichever comes first; each chunk is followed by one
//                                MessageIndex record per channel that has messages in it
//   DataEnd                      CRC-32 of everything before it
//   Summary: Schemas, Channels, Statistics, ChunkIndexes
//   SummaryOffsets               one per group of the summary
//   Footer                       summary_start, summary_offset_start, summary CRC
//   Magic
//
// Attachments (addAttachment) are top-level records in the data section, between chunks; the
// summary lists them in an AttachmentIndex group after the schemas, channels and statistics.
//
// Chunks are uncompressed (compression ""): the recorder's JSON compresses well, but neither
// lz4 nor zstd is needed for correctness and uncompressed chunks keep the writer dependency-free.
//
// Streaming: a chunk is written to the sink and the sink flushed as soon as the chunk is full or
// old enough, so memory use does not grow with the length of a run (only the chunk index, a few
// dozen bytes per chunk, does) and a file cut off by a crash is readable by a streaming reader up
// to its last complete chunk.
//
// Determinism: nothing in the file depends on the wall clock or on memory addresses; the same
// calls produce the same bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace hil::record {

/// CRC-32 as MCAP defines it (the zlib / IEEE 802.3 one: reflected polynomial 0xEDB88320,
/// initial value and final xor 0xFFFFFFFF). Incremental: update() any number of times.
class Crc32 {
 public:
  /// Real-time.
  void update(const std::uint8_t* data, std::size_t size) noexcept;
  void update(std::span<const std::uint8_t> data) noexcept { update(data.data(), data.size()); }
  [[nodiscard]] std::uint32_t value() const noexcept { return state_ ^ 0xFFFFFFFFU; }
  void reset() noexcept { state_ = 0xFFFFFFFFU; }

 private:
  std::uint32_t state_{0xFFFFFFFFU};
};

/// One-shot CRC-32 of a byte range.
[[nodiscard]] std::uint32_t crc32(std::span<const std::uint8_t> data) noexcept;
[[nodiscard]] std::uint32_t crc32(std::string_view data) noexcept;

/// Where the bytes go. write() and flush() report failure instead of throwing, because they are
/// called on the recording path.
class ByteSink {
 public:
  ByteSink() = default;
  ByteSink(const ByteSink&) = delete;
  ByteSink& operator=(const ByteSink&) = delete;
  virtual ~ByteSink() = default;

  [[nodiscard]] virtual bool write(const std::uint8_t* data, std::size_t size) noexcept = 0;
  /// Hands buffered bytes to the operating system (not fsync: surviving a process crash is the
  /// aim, not surviving a power cut).
  [[nodiscard]] virtual bool flush() noexcept = 0;
  /// Flushes and releases the underlying resource. Called once, by McapWriter::close().
  [[nodiscard]] virtual bool close() noexcept = 0;
  /// What went wrong, after a false return.
  [[nodiscard]] virtual std::string error() const = 0;
};

/// A file, written with POSIX write(2) through a 64 KiB buffer; EINTR (a signal arriving during
/// a write, e.g. the runtime's SIGINT handler) is retried, never treated as an error.
class FileSink final : public ByteSink {
 public:
  /// Not real-time. Creates or truncates the file.
  /// @throws std::runtime_error naming the path and the reason when it cannot be opened.
  explicit FileSink(const std::string& path);
  ~FileSink() override;

  [[nodiscard]] bool write(const std::uint8_t* data, std::size_t size) noexcept override;
  [[nodiscard]] bool flush() noexcept override;
  [[nodiscard]] bool close() noexcept override;
  [[nodiscard]] std::string error() const override { return error_; }

 private:
  bool writeAll(const std::uint8_t* data, std::size_t size) noexcept;

  std::string path_;
  int fd_{-1};
  std::vector<std::uint8_t> buffer_;
  std::size_t used_{0};
  std::string error_;
};

/// Bytes kept in memory (tests, benchmarks).
class MemorySink final : public ByteSink {
 public:
  [[nodiscard]] bool write(const std::uint8_t* data, std::size_t size) noexcept override;
  [[nodiscard]] bool flush() noexcept override { return true; }
  [[nodiscard]] bool close() noexcept override { return true; }
  [[nodiscard]] std::string error() const override { return error_; }
  [[nodiscard]] const std::vector<std::uint8_t>& bytes() const noexcept { return bytes_; }
  /// Drops what was written so far but keeps counting (a benchmark's sink that stays small).
  void discard() noexcept { bytes_.clear(); }

 private:
  std::vector<std::uint8_t> bytes_;
  std::string error_;
};

struct McapWriterOptions {
  std::string profile;                ///< Header profile; "" = no well-known profile
  std::string library;                ///< Header library, e.g. "hil 0.1.0"
  std::size_t chunk_size{1U << 20U};  ///< [bytes] of records before a chunk is written
  std::uint64_t chunk_duration_ns{1'000'000'000U};  ///< [ns] of log time before a chunk is written
};

/// Statistics of what was written so far.
struct McapCounts {
  std::uint64_t messages{0};
  std::uint32_t chunks{0};
  std::uint64_t bytes{0};  ///< handed to the sink
};

class McapWriter {
 public:
  /// Not real-time. Writes the magic and the Header record.
  /// @throws std::invalid_argument for a null sink or a zero chunk size, std::runtime_error when
  ///         the sink fails on the first bytes.
  McapWriter(std::unique_ptr<ByteSink> sink, McapWriterOptions options);
  /// Not real-time. Opens `path` with a FileSink. @throws as FileSink and the constructor above.
  static std::unique_ptr<McapWriter> toFile(const std::string& path, McapWriterOptions options);

  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;
  /// Closes the file properly if close() was not called (errors are then only in error()).
  ~McapWriter();

  /// Not real-time. Adds a schema and returns its id (1, 2, ...; 0 means "no schema" in MCAP).
  /// @throws std::invalid_argument for an empty name or encoding, std::length_error past 65535
  ///         schemas, std::logic_error after close(), std::runtime_error if the sink fails.
  std::uint16_t addSchema(std::string_view name, std::string_view encoding, std::string_view data);

  /// Not real-time. Adds a channel and returns its id (1, 2, ...). `schema_id` 0 means none.
  /// @throws std::invalid_argument for an unknown schema, an empty topic or encoding or a topic
  ///         already added, std::length_error past 65535 channels, std::logic_error after
  ///         close(), std::runtime_error if the sink fails.
  std::uint16_t addChannel(std::uint16_t schema_id, std::string_view topic,
                           std::string_view message_encoding,
                           const std::vector<std::pair<std::string, std::string>>& metadata = {});

  /// Not real-time. Writes an Attachment record (a file carried along, e.g. the URDF of a
  /// recorded robot) at top level, never inside a chunk, and lists it in the summary (an
  /// AttachmentIndex). Times are given, not read from a clock, so files stay reproducible.
  /// @throws std::invalid_argument for an empty name, std::logic_error after close(),
  ///         std::runtime_error if the sink fails.
  void addAttachment(std::string_view name, std::string_view media_type, std::string_view data,
                     std::uint64_t log_time_ns = 0, std::uint64_t create_time_ns = 0);

  /// Real-time once warmed up (the chunk buffer is allocated up front; a per-channel index grows
  /// only in the first chunk). Appends one message to the open chunk and writes the chunk when
  /// it is full or old enough. Returns false (and sets error()) for an unknown channel, after
  /// close(), or when the sink failed; the writer then refuses further messages but close()
  /// still tries to finish the file.
  [[nodiscard]] bool write(std::uint16_t channel_id, std::uint64_t log_time_ns,
                           std::uint64_t publish_time_ns,
                           std::span<const std::uint8_t> data) noexcept;
  [[nodiscard]] bool write(std::uint16_t channel_id, std::uint64_t log_time_ns,
                           std::uint64_t publish_time_ns, std::string_view data) noexcept;

  /// Writes the open chunk now (no-op when it is empty).
  [[nodiscard]] bool flushChunk() noexcept;

  /// Writes the last chunk, DataEnd, the summary, the summary offsets, the footer and the
  /// closing magic, then closes the sink. Idempotent: a second call returns the first result.
  /// Not async-signal-safe: a SIGINT/SIGTERM handler only sets a flag, and the loop that sees
  /// the flag calls close(). Returns false (see error()) if any byte could not be written.
  [[nodiscard]] bool close() noexcept;
  /// Stops writing without finishing the file (no last chunk, no summary): after a write that
  /// failed (a full disk), finishing would append to a torn record. The sink is closed; what
  /// reached the file stays readable by a streaming reader up to its last complete chunk.
  void abandon() noexcept;

  [[nodiscard]] bool closed() const noexcept { return closed_; }
  [[nodiscard]] bool ok() const noexcept { return error_.empty(); }
  [[nodiscard]] const std::string& error() const noexcept { return error_; }
  [[nodiscard]] McapCounts counts() const noexcept;
  [[nodiscard]] std::size_t channelCount() const noexcept { return channels_.size(); }

 private:
  struct Schema {
    std::string name;
    std::string encoding;
    std::string data;
  };
  struct Channel {
    std::uint16_t schema_id;
    std::string topic;
    std::string message_encoding;
    std::vector<std::pair<std::string, std::string>> metadata;
    std::uint64_t message_count{0};
    std::uint32_t sequence{0};
    // (log_time, offset in the chunk's records) of this channel's messages in the open chunk.
    std::vector<std::pair<std::uint64_t, std::uint64_t>> index;
  };
  struct AttachmentIndex {
    std::uint64_t offset;  // of the Attachment record, from the start of the file
    std::uint64_t length;  // of the whole record, opcode and length included
    std::uint64_t log_time;
    std::uint64_t create_time;
    std::uint64_t data_size;
    std::string name;
    std::string media_type;
  };
  struct ChunkIndex {
    std::uint64_t start_time;
    std::uint64_t end_time;
    std::uint64_t chunk_offset;
    std::uint64_t chunk_length;
    std::vector<std::pair<std::uint16_t, std::uint64_t>> message_index_offsets;
    std::uint64_t message_index_length;
    std::uint64_t records_size;
  };

  bool emit(const std::uint8_t* data, std::size_t size) noexcept;
  bool emit(const std::vector<std::uint8_t>& bytes) noexcept {
    return emit(bytes.data(), bytes.size());
  }
  void fail(std::string message) noexcept;
  void requireOpen(const char* what) const;
  bool writeChunk() noexcept;
  bool writeSummary() noexcept;

  std::unique_ptr<ByteSink> sink_;
  McapWriterOptions options_;
  std::vector<Schema> schemas_;    // id = index + 1
  std::vector<Channel> channels_;  // id = index + 1

  std::vector<std::uint8_t> chunk_;    // records of the open chunk
  std::vector<std::uint8_t> scratch_;  // record headers, message indexes, summary
  std::uint64_t chunk_start_{0};       // log time range of the open chunk
  std::uint64_t chunk_end_{0};
  std::uint64_t chunk_messages_{0};
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<AttachmentIndex> attachment_indexes_;

  std::uint64_t position_{0};  // bytes handed to the sink
  Crc32 data_crc_;             // everything from the magic to just before DataEnd
  bool in_data_section_{true};
  std::uint64_t message_count_{0};
  std::uint64_t message_start_{0};
  std::uint64_t message_end_{0};

  bool closed_{false};
  bool close_result_{false};
  std::string error_;
};

}  // namespace hil::record
