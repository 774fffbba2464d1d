#include "drivers/svh/svh_protocol.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include "drivers/byte_io.hpp"

namespace hil::drivers::svh {

namespace {

// Payloads are little-endian (drivers/byte_io.hpp) over the fixed payload array: writes past
// kMaxPayload are dropped, reads past it give 0, and every decoder checks the frame's length
// first (hasPayload).

Frame padded(std::uint8_t index, Command command, std::uint8_t channel) noexcept {
  Frame f;
  f.index = index;
  f.address = makeAddress(command, channel);
  f.length = static_cast<std::uint16_t>(kMaxPayload);
  return f;
}

bool hasPayload(const Frame& f, std::size_t size) noexcept {
  return f.length >= size && f.length <= kMaxPayload;
}

// The ten floats of both settings kinds, in wire order.
using TenFloats = std::array<float, 10>;

Frame encodeTen(std::uint8_t index, Command command, std::uint8_t channel,
                const TenFloats& v) noexcept {
  Frame f = padded(index, command, channel);
  ByteWriter w(f.payload);
  for (const float x : v) w.f32(x);
  return f;
}

bool decodeTen(const Frame& f, TenFloats& v) noexcept {
  if (!hasPayload(f, kSettingsSize)) return false;
  ByteReader r(f.payload);
  for (float& x : v) x = r.f32();
  return true;
}

}  // namespace

bool isKnownCommand(std::uint8_t code) noexcept { return code <= 0x0C; }

std::string_view toString(Command command) noexcept {
  switch (command) {
    case Command::kGetFeedback: return "get feedback";
    case Command::kSetTarget: return "set target";
    case Command::kGetFeedbackAll: return "get feedback (all)";
    case Command::kSetTargetAll: return "set targets (all)";
    case Command::kGetPositionSettings: return "get position settings";
    case Command::kSetPositionSettings: return "set position settings";
    case Command::kGetCurrentSettings: return "get current settings";
    case Command::kSetCurrentSettings: return "set current settings";
    case Command::kGetControllerState: return "get controller state";
    case Command::kSetControllerState: return "set controller state";
    case Command::kGetEncoderScalings: return "get encoder scalings";
    case Command::kSetEncoderScalings: return "set encoder scalings";
    case Command::kGetFirmwareInfo: return "get firmware info";
  }
  return "unknown command";
}

Checksums checksums(std::span<const std::uint8_t> payload) noexcept {
  Checksums c;
  for (const std::uint8_t b : payload) {
    c.sum = static_cast<std::uint8_t>(c.sum + b);
    c.x_or = static_cast<std::uint8_t>(c.x_or ^ b);
  }
  return c;
}

std::size_t encodeFrame(const Frame& frame, std::span<std::uint8_t> out) noexcept {
  const std::size_t n = frame.length;
  if (n > kMaxPayload) return 0;
  const std::size_t total = kHeaderSize + n + kTrailerSize;
  if (out.size() < total) return 0;
  out[0] = kSync0;
  out[1] = kSync1;
  out[2] = frame.index;
  out[3] = frame.address;
  ByteWriter(out.subspan(4, 2)).u16(static_cast<std::uint16_t>(n));
  std::memcpy(out.data() + kHeaderSize, frame.payload.data(), n);
  const Checksums c = checksums(std::span<const std::uint8_t>(frame.payload.data(), n));
  out[kHeaderSize + n] = c.sum;
  out[kHeaderSize + n + 1] = c.x_or;
  return total;
}

Frame makeRequest(std::uint8_t index, Command command, std::uint8_t channel) noexcept {
  return padded(index, command, channel);
}

Frame encodeTarget(std::uint8_t index, std::uint8_t channel, std::int32_t target_ticks) noexcept {
  Frame f = padded(index, Command::kSetTarget, channel);
  ByteWriter(f.payload).i32(target_ticks);
  return f;
}

bool decodeTarget(const Frame& frame, std::int32_t& target_ticks) noexcept {
  if (!hasPayload(frame, 4)) return false;
  target_ticks = ByteReader(frame.payload).i32();
  return true;
}

Frame encodeTargetAll(std::uint8_t index,
                      const std::array<std::int32_t, kChannels>& ticks) noexcept {
  Frame f = padded(index, Command::kSetTargetAll, 0);
  ByteWriter w(f.payload);
  for (const std::int32_t t : ticks) w.i32(t);
  return f;
}

bool decodeTargetAll(const Frame& frame, std::array<std::int32_t, kChannels>& ticks) noexcept {
  if (!hasPayload(frame, kTargetAllSize)) return false;
  ByteReader r(frame.payload);
  for (std::int32_t& t : ticks) t = r.i32();
  return true;
}

Frame encodeFeedback(std::uint8_t index, Command command, std::uint8_t channel,
                     const Feedback& feedback) noexcept {
  Frame f = padded(index, command, channel);
  ByteWriter w(f.payload);
  w.i32(feedback.position_ticks);
  w.i16(feedback.current_mA);
  return f;
}

bool decodeFeedback(const Frame& frame, Feedback& feedback) noexcept {
  if (!hasPayload(frame, kFeedbackSize)) return false;
  ByteReader r(frame.payload);
  feedback.position_ticks = r.i32();
  feedback.current_mA = r.i16();
  return true;
}

Frame encodeFeedbackAll(std::uint8_t index, Command command, const FeedbackAll& feedback) noexcept {
  Frame f = padded(index, command, 0);
  ByteWriter w(f.payload);
  for (const std::int32_t p : feedback.position_ticks) w.i32(p);
  for (const std::int16_t c : feedback.current_mA) w.i16(c);
  return f;
}

bool decodeFeedbackAll(const Frame& frame, FeedbackAll& feedback) noexcept {
  if (!hasPayload(frame, kFeedbackAllSize)) return false;
  ByteReader r(frame.payload);
  for (std::int32_t& p : feedback.position_ticks) p = r.i32();
  for (std::int16_t& c : feedback.current_mA) c = r.i16();
  return true;
}

Frame encodePositionSettings(std::uint8_t index, Command command, std::uint8_t channel,
                             const PositionSettings& s) noexcept {
  return encodeTen(index, command, channel,
                   {s.wmn, s.wmx, s.dwmx, s.ky, s.dt, s.imn, s.imx, s.kp, s.ki, s.kd});
}

bool decodePositionSettings(const Frame& frame, PositionSettings& s) noexcept {
  TenFloats v{};
  if (!decodeTen(frame, v)) return false;
  s = {v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9]};
  return true;
}

Frame encodeCurrentSettings(std::uint8_t index, Command command, std::uint8_t channel,
                            const CurrentSettings& s) noexcept {
  return encodeTen(index, command, channel,
                   {s.wmn, s.wmx, s.ky, s.dt, s.imn, s.imx, s.kp, s.ki, s.umn, s.umx});
}

bool decodeCurrentSettings(const Frame& frame, CurrentSettings& s) noexcept {
  TenFloats v{};
  if (!decodeTen(frame, v)) return false;
  s = {v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9]};
  return true;
}

Frame encodeControllerState(std::uint8_t index, Command command,
                            const ControllerState& s) noexcept {
  Frame f = padded(index, command, 0);
  ByteWriter w(f.payload);
  w.u16(s.pwm_fault);
  w.u16(s.pwm_otw);
  w.u16(s.pwm_reset);
  w.u16(s.pwm_active);
  w.u16(s.pos_ctrl);
  w.u16(s.cur_ctrl);
  return f;
}

bool decodeControllerState(const Frame& frame, ControllerState& s) noexcept {
  if (!hasPayload(frame, kControllerStateSize)) return false;
  ByteReader r(frame.payload);
  s.pwm_fault = r.u16();
  s.pwm_otw = r.u16();
  s.pwm_reset = r.u16();
  s.pwm_active = r.u16();
  s.pos_ctrl = r.u16();
  s.cur_ctrl = r.u16();
  return true;
}

Frame encodeEncoderScalings(std::uint8_t index, Command command,
                            const EncoderScalings& scalings) noexcept {
  Frame f = padded(index, command, 0);
  ByteWriter w(f.payload);
  for (const std::uint32_t s : scalings.scaling) w.u32(s);
  return f;
}

bool decodeEncoderScalings(const Frame& frame, EncoderScalings& scalings) noexcept {
  if (!hasPayload(frame, kEncoderScalingsSize)) return false;
  ByteReader r(frame.payload);
  for (std::uint32_t& s : scalings.scaling) s = r.u32();
  return true;
}

Frame encodeFirmwareInfo(std::uint8_t index, const FirmwareInfo& info) noexcept {
  Frame f = padded(index, Command::kGetFirmwareInfo, 0);
  ByteWriter w(f.payload);
  for (const char c : info.svh) w.u8(static_cast<std::uint8_t>(c));
  w.u16(info.version_major);
  w.u16(info.version_minor);
  for (const char c : info.text) w.u8(static_cast<std::uint8_t>(c));
  return f;
}

bool decodeFirmwareInfo(const Frame& frame, FirmwareInfo& info) noexcept {
  if (!hasPayload(frame, kFirmwareInfoSize)) return false;
  ByteReader r(frame.payload);
  for (char& c : info.svh) c = static_cast<char>(r.u8());
  info.version_major = r.u16();
  info.version_minor = r.u16();
  for (char& c : info.text) c = static_cast<char>(r.u8());
  return true;
}

// ---------------------------------------------------------------------------------------------

void StreamParser::drop(std::size_t n) noexcept {
  if (n >= size_) {
    size_ = 0;
    return;
  }
  std::memmove(buffer_.data(), buffer_.data() + n, size_ - n);
  size_ -= n;
}

bool StreamParser::push(std::uint8_t byte, Frame& out) noexcept {
  if (size_ >= buffer_.size()) drop(1);  // cannot happen (scan consumes full frames); defensive
  buffer_[size_++] = byte;
  return scan(out);
}

// Looks at the buffer from its start. Invariant on return: the buffer is empty or holds a
// proper prefix of a frame that may still become valid.
bool StreamParser::scan(Frame& out) noexcept {
  while (size_ > 0) {
    if (buffer_[0] != kSync0) {
      ++counters_.garbage_bytes;
      drop(1);
      continue;
    }
    if (size_ < 2) return false;
    if (buffer_[1] != kSync1) {
      ++counters_.garbage_bytes;
      drop(1);
      continue;
    }
    if (size_ < kHeaderSize) return false;
    const std::size_t length =
        ByteReader(std::span<const std::uint8_t>(buffer_).subspan(4, 2)).u16();
    if (length > kMaxPayload) {
      ++counters_.bad_length;
      drop(1);  // the sync byte; search again from the next one
      continue;
    }
    const std::size_t total = kHeaderSize + length + kTrailerSize;
    if (size_ < total) return false;
    const Checksums c =
        checksums(std::span<const std::uint8_t>(buffer_.data() + kHeaderSize, length));
    if (c.sum != buffer_[kHeaderSize + length] || c.x_or != buffer_[kHeaderSize + length + 1]) {
      ++counters_.bad_checksum;
      drop(1);
      continue;
    }
    out.index = buffer_[2];
    out.address = buffer_[3];
    out.length = static_cast<std::uint16_t>(length);
    out.payload.fill(0);
    std::memcpy(out.payload.data(), buffer_.data() + kHeaderSize, length);
    ++counters_.frames;
    drop(total);
    return true;
  }
  return false;
}

// ---------------------------------------------------------------------------------------------

SoftLimits softLimitsFrom(std::int32_t hard_stop_ticks, const HomeSettings& home) noexcept {
  return {hard_stop_ticks + home.min_offset, hard_stop_ticks + home.max_offset,
          hard_stop_ticks + home.idle_offset};
}

double ticksToRadFactor(const HomeSettings& home) noexcept {
  const double span = static_cast<double>(home.max_offset) - static_cast<double>(home.min_offset);
  if (span == 0.0) return 0.0;
  return home.range_rad / span * static_cast<double>(-home.direction);
}

std::int32_t zeroTicks(const SoftLimits& limits, const HomeSettings& home) noexcept {
  return home.direction > 0 ? limits.max_ticks : limits.min_ticks;
}

double ticksToRad(std::int32_t ticks, const SoftLimits& limits, const HomeSettings& home) noexcept {
  const double rad = (static_cast<double>(ticks) - static_cast<double>(zeroTicks(limits, home))) *
                     ticksToRadFactor(home);
  return rad > 0.0 ? rad : 0.0;
}

std::int32_t radToTicks(double rad, const SoftLimits& limits, const HomeSettings& home) noexcept {
  const double factor = ticksToRadFactor(home);
  const double zero = static_cast<double>(zeroTicks(limits, home));
  if (!std::isfinite(rad) || factor == 0.0) return zeroTicks(limits, home);
  double t = std::round(zero + rad / factor);
  const double lo = static_cast<double>(limits.min_ticks);
  const double hi = static_cast<double>(limits.max_ticks);
  if (t < lo) t = lo;
  if (t > hi) t = hi;
  return static_cast<std::int32_t>(t);
}

}  // namespace hil::drivers::svh
