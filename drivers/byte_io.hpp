// Little-endian integers and IEEE floats to and from bytes: the SVH and SMP wire formats and the
// batch runner's result records. ByteWriter fills a fixed range (real-time encoders: noexcept,
// no allocation), ByteAppender grows a string, ByteReader reads with a bounds check at every
// read. Not for big-endian formats (RDT keeps its own, network order).
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>

namespace hil::drivers {

/// The typed writes, for a `Sink` with `void put(std::uint8_t)`; noexcept when its put() is.
template <typename Sink>
class LittleEndianWrites {
 public:
  void u8(std::uint8_t v) noexcept(kNoThrow) { sink().put(v); }
  void u16(std::uint16_t v) noexcept(kNoThrow) { write(v); }
  void u32(std::uint32_t v) noexcept(kNoThrow) { write(v); }
  void u64(std::uint64_t v) noexcept(kNoThrow) { write(v); }
  void i16(std::int16_t v) noexcept(kNoThrow) { write(static_cast<std::uint16_t>(v)); }
  void i32(std::int32_t v) noexcept(kNoThrow) { write(static_cast<std::uint32_t>(v)); }
  void f32(float v) noexcept(kNoThrow) { write(std::bit_cast<std::uint32_t>(v)); }
  void f64(double v) noexcept(kNoThrow) { write(std::bit_cast<std::uint64_t>(v)); }

 private:
  static constexpr bool kNoThrow = noexcept(std::declval<Sink&>().put(std::uint8_t{}));

  template <typename Unsigned>
  void write(Unsigned v) noexcept(kNoThrow) {
    for (std::size_t i = 0; i < sizeof v; ++i) sink().put(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  Sink& sink() noexcept { return static_cast<Sink&>(*this); }
};

/// Writes into `out` from its start. Bytes past its end are dropped (size() still counts them),
/// so an encoder that got its sizes wrong truncates instead of overrunning. Real-time safe.
class ByteWriter : public LittleEndianWrites<ByteWriter> {
 public:
  explicit ByteWriter(std::span<std::uint8_t> out) noexcept : out_(out) {}
  void put(std::uint8_t v) noexcept {
    if (at_ < out_.size()) out_[at_] = v;
    ++at_;
  }
  /// Bytes written, including any dropped past the end.
  [[nodiscard]] std::size_t size() const noexcept { return at_; }

 private:
  std::span<std::uint8_t> out_;
  std::size_t at_{0};
};

/// Appends to a string it owns (allocates: not for real-time code).
class ByteAppender : public LittleEndianWrites<ByteAppender> {
 public:
  void put(std::uint8_t v) { out_ += static_cast<char>(v); }
  void bytes(std::string_view s) { out_.append(s); }
  /// The bytes so far; the appender is left empty.
  [[nodiscard]] std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

/// Reads from `in` from its start. Past the end each missing byte reads as 0 (and chars() gives
/// an empty view), so nothing is read out of bounds: callers check remaining() first, or the
/// payload's size once before reading a record of known size. Real-time safe.
class ByteReader {
 public:
  explicit ByteReader(std::span<const std::uint8_t> in) noexcept : in_(in) {}
  explicit ByteReader(std::string_view in) noexcept
      : in_(reinterpret_cast<const std::uint8_t*>(in.data()), in.size()) {}

  std::uint8_t u8() noexcept { return at_ < in_.size() ? in_[at_++] : 0; }
  std::uint16_t u16() noexcept { return read<std::uint16_t>(); }
  std::uint32_t u32() noexcept { return read<std::uint32_t>(); }
  std::uint64_t u64() noexcept { return read<std::uint64_t>(); }
  std::int16_t i16() noexcept { return static_cast<std::int16_t>(u16()); }
  std::int32_t i32() noexcept { return static_cast<std::int32_t>(u32()); }
  float f32() noexcept { return std::bit_cast<float>(u32()); }
  double f64() noexcept { return std::bit_cast<double>(u64()); }
  /// The next `n` bytes as text, or an empty view when fewer are left.
  std::string_view chars(std::size_t n) noexcept {
    if (n > remaining()) return {};
    const std::string_view s(reinterpret_cast<const char*>(in_.data() + at_), n);
    at_ += n;
    return s;
  }

  /// Bytes read so far [bytes from the start].
  [[nodiscard]] std::size_t position() const noexcept { return at_; }
  [[nodiscard]] std::size_t size() const noexcept { return in_.size(); }
  [[nodiscard]] std::size_t remaining() const noexcept { return in_.size() - at_; }

 private:
  template <typename Unsigned>
  Unsigned read() noexcept {
    Unsigned v = 0;
    for (std::size_t i = 0; i < sizeof v; ++i)
      v |= static_cast<Unsigned>(Unsigned{u8()} << (8 * i));
    return v;
  }

  std::span<const std::uint8_t> in_;
  std::size_t at_{0};
};

}  // namespace hil::drivers
