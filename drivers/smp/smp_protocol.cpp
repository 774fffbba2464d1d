#include "drivers/smp/smp_protocol.hpp"

#include "drivers/device_uri.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cstring>

#include "drivers/byte_io.hpp"

namespace hil::drivers::smp {

namespace {

constexpr std::uint8_t kO = 0x4F;  // 'O'
constexpr std::uint8_t kK = 0x4B;  // 'K'

// The parameters after the command byte, little-endian (drivers/byte_io.hpp).
ByteWriter params(Message& m) noexcept { return ByteWriter(std::span(m.body).subspan(1)); }
ByteReader params(const Message& m) noexcept {
  return ByteReader(std::span<const std::uint8_t>(m.body).subspan(1));
}

Message message(std::uint8_t module, Origin origin, std::uint8_t command,
                std::uint8_t d_len) noexcept {
  Message m;
  m.module = module;
  m.origin = origin;
  m.d_len = d_len;
  m.body[0] = command;
  return m;
}

constexpr std::uint8_t code(Command c) noexcept { return static_cast<std::uint8_t>(c); }

}  // namespace

std::string_view toString(Command command) noexcept {
  switch (command) {
    case Command::kGetConfig: return "GET_CONFIG";
    case Command::kSetConfig: return "SET_CONFIG";
    case Command::kFragStart: return "FRAG_START";
    case Command::kFragMiddle: return "FRAG_MIDDLE";
    case Command::kFragEnd: return "FRAG_END";
    case Command::kError: return "CMD_ERROR";
    case Command::kWarning: return "CMD_WARNING";
    case Command::kInfo: return "CMD_INFO";
    case Command::kAck: return "CMD_ACK";
    case Command::kFastStop: return "CMD_FAST_STOP";
    case Command::kStop: return "CMD_STOP";
    case Command::kReference: return "CMD_REFERENCE";
    case Command::kMoveBlocked: return "CMD_MOVE_BLOCKED";
    case Command::kPosReached: return "CMD_POS_REACHED";
    case Command::kGetState: return "GET_STATE";
    case Command::kMovePos: return "MOVE_POS";
    case Command::kMovePosTime: return "MOVE_POS_TIME";
    case Command::kMoveCur: return "MOVE_CUR";
    case Command::kMoveVel: return "MOVE_VEL";
    case Command::kMovePosRel: return "MOVE_POS_REL";
    case Command::kReboot: return "CMD_REBOOT";
  }
  return "unknown command";
}

std::string_view toString(ErrorCode c) noexcept {
  switch (c) {
    case ErrorCode::kNone: return "no error";
    case ErrorCode::kUnknownCommand: return "unknown command";
    case ErrorCode::kNotReferenced: return "not referenced";
    case ErrorCode::kMessageLength: return "D-Len does not fit the command";
    case ErrorCode::kWrongParameter: return "wrong parameter";
    case ErrorCode::kSoftLow: return "below the software low limit";
    case ErrorCode::kSoftHigh: return "above the software high limit";
    case ErrorCode::kFastStop: return "fast stop";
    case ErrorCode::kTow: return "following (tow) error";
    case ErrorCode::kFragmentation: return "fragmentation error";
    case ErrorCode::kCurrent: return "over-current";
  }
  return "unknown error code";
}

std::size_t framesFor(std::size_t d_len) noexcept {
  if (d_len == 0 || d_len > kMaxDLen) return 0;
  if (d_len <= kMaxSingleFrameDLen) return 1;
  return (d_len + kFragmentPayload - 1) / kFragmentPayload;
}

std::size_t encodeMessage(const Message& m, std::span<can_frame> out) noexcept {
  const std::size_t n = framesFor(m.d_len);
  if (n == 0 || out.size() < n) return 0;
  const canid_t id = canIdOf(m.origin, m.module);
  if (n == 1) {
    can_frame& f = out[0];
    std::memset(&f, 0, sizeof f);
    f.can_id = id;
    f.len = static_cast<std::uint8_t>(m.d_len + 1);
    f.data[0] = m.d_len;
    std::memcpy(f.data + 1, m.body.data(), m.d_len);
    return 1;
  }
  std::size_t sent = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t remaining = m.d_len - sent;
    const std::size_t chunk = std::min(remaining, kFragmentPayload);
    can_frame& f = out[k];
    std::memset(&f, 0, sizeof f);
    f.can_id = id;
    f.len = static_cast<std::uint8_t>(2 + chunk);
    f.data[0] = static_cast<std::uint8_t>(remaining);
    f.data[1] = k == 0                          ? code(Command::kFragStart)
                : remaining <= kFragmentPayload ? code(Command::kFragEnd)
                                                : code(Command::kFragMiddle);
    std::memcpy(f.data + 2, m.body.data() + sent, chunk);
    sent += chunk;
  }
  return n;
}

// ---------------------------------------------------------------------------------------------

FrameParser::FrameParser(Origin origin, std::uint8_t first_module, std::size_t count) noexcept
    : origin_(origin),
      first_(first_module),
      count_(std::min({count, kMaxModules, std::size_t{256} - first_module})) {}

void FrameParser::reset() noexcept {
  for (Partial& p : partial_) p.active = false;
}

FeedResult FrameParser::feed(const can_frame& f, Message& out) noexcept {
  ++counters_.frames;
  if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0 || f.len > CAN_MAX_DLEN) {
    ++counters_.bad_frame;
    return FeedResult::kDropped;
  }
  const canid_t id = f.can_id & CAN_SFF_MASK;
  const canid_t base = id & 0x700u;
  const auto module = static_cast<std::uint8_t>(id & 0xFFu);
  Origin origin{};
  if (origin_ == Origin::kHost && base == kHostToModuleBase) {
    origin = Origin::kHost;
  } else if (origin_ != Origin::kHost && base == kModuleToHostBase) {
    origin = Origin::kModule;
  } else if (origin_ != Origin::kHost && base == kDiagnosisBase) {
    origin = Origin::kDiagnosis;
  } else {
    ++counters_.foreign_id;
    return FeedResult::kDropped;
  }
  if (module < first_ || static_cast<std::size_t>(module - first_) >= count_) {
    ++counters_.foreign_id;
    return FeedResult::kDropped;
  }
  const std::size_t slot = static_cast<std::size_t>(module - first_);
  if (f.len < 2 || f.data[0] == 0) {
    ++counters_.bad_length;
    return FeedResult::kDropped;
  }
  const std::uint8_t second = f.data[1];
  const bool is_fragment = second == code(Command::kFragStart) ||
                           second == code(Command::kFragMiddle) ||
                           second == code(Command::kFragEnd);
  // The fragment codes 0x84..0x86 are no command of their own, so the second byte tells a
  // fragment from a single-frame message unambiguously.
  if (is_fragment) return fragment(slot, origin, module, f, out);
  if (f.data[0] > kMaxSingleFrameDLen || f.data[0] + 1u != f.len) {
    ++counters_.bad_length;
    return FeedResult::kDropped;
  }
  out.module = module;
  out.origin = origin;
  out.d_len = f.data[0];
  out.body.fill(0);
  std::memcpy(out.body.data(), f.data + 1, out.d_len);
  ++counters_.messages;
  return FeedResult::kMessage;
}

FeedResult FrameParser::fragment(std::size_t slot, Origin origin, std::uint8_t module,
                                 const can_frame& f, Message& out) noexcept {
  Partial& p = partial_[slot];
  const std::uint8_t remaining = f.data[0];
  const std::size_t carried = f.len - 2u;
  const std::uint8_t kind = f.data[1];
  if (kind == code(Command::kFragStart)) {
    if (p.active) {
      ++counters_.fragment_aborted;
      p.active = false;
    }
    if (remaining > kMaxDLen) {
      ++counters_.too_long;
      return FeedResult::kDropped;
    }
    // A START exists only for D-Len > 7 and is always full (6 bytes).
    if (remaining <= kMaxSingleFrameDLen || carried != kFragmentPayload) {
      ++counters_.bad_length;
      return FeedResult::kDropped;
    }
    p.active = true;
    p.d_len = remaining;
    p.received = 0;
    p.body.fill(0);
    std::memcpy(p.body.data(), f.data + 2, carried);
    p.received = static_cast<std::uint8_t>(carried);
    ++counters_.fragments;
    return FeedResult::kFragment;
  }
  if (!p.active) {
    ++counters_.fragment_orphan;
    return FeedResult::kDropped;
  }
  const std::size_t left = p.d_len - p.received;
  const bool is_end = kind == code(Command::kFragEnd);
  // MIDDLE: exactly 6 bytes and more than 6 left; END: exactly what is left (1..6).
  const bool fits =
      remaining == left && (is_end ? (left <= kFragmentPayload && carried == left)
                                   : (left > kFragmentPayload && carried == kFragmentPayload));
  if (!fits) {
    ++counters_.fragment_broken;
    p.active = false;
    return FeedResult::kDropped;
  }
  std::memcpy(p.body.data() + p.received, f.data + 2, carried);
  p.received = static_cast<std::uint8_t>(p.received + carried);
  ++counters_.fragments;
  if (!is_end) return FeedResult::kFragment;
  p.active = false;
  out.module = module;
  out.origin = origin;
  out.d_len = p.d_len;
  out.body = p.body;
  ++counters_.messages;
  return FeedResult::kMessage;
}

// ---------------------------------------------------------------------------------------------

Message makeCommand(std::uint8_t module, Command command) noexcept {
  return message(module, Origin::kHost, code(command), 1);
}

Message makeMovePos(std::uint8_t module, float position_deg) noexcept {
  Message m = message(module, Origin::kHost, code(Command::kMovePos), 5);
  params(m).f32(position_deg);
  return m;
}

Message makeGetState(std::uint8_t module, float period_s, std::uint8_t mode) noexcept {
  Message m = message(module, Origin::kHost, code(Command::kGetState), 6);
  ByteWriter w = params(m);
  w.f32(period_s);
  w.u8(mode);
  return m;
}

Message makeOk(std::uint8_t module, Command command) noexcept {
  Message m = message(module, Origin::kModule, code(command), 3);
  m.body[1] = kO;
  m.body[2] = kK;
  return m;
}

Message makeFailure(std::uint8_t module, std::uint8_t command, ErrorCode c) noexcept {
  Message m = message(module, Origin::kModule, command, 2);
  m.body[1] = static_cast<std::uint8_t>(c);
  return m;
}

Message makeErrorImpulse(std::uint8_t module, ErrorCode c) noexcept {
  Message m = message(module, Origin::kDiagnosis, code(Command::kError), 2);
  m.body[1] = static_cast<std::uint8_t>(c);
  return m;
}

Message makeMovePosReply(std::uint8_t module, float time_s) noexcept {
  Message m = message(module, Origin::kModule, code(Command::kMovePos), 5);
  params(m).f32(time_s);
  return m;
}

std::size_t stateDLen(std::uint8_t mode) noexcept {
  return 1 + 4 * static_cast<std::size_t>(std::popcount(static_cast<unsigned>(mode & 0x07u))) + 2;
}

Message makeState(std::uint8_t module, std::uint8_t mode, const ModuleState& s) noexcept {
  Message m = message(module, Origin::kModule, code(Command::kGetState),
                      static_cast<std::uint8_t>(stateDLen(mode)));
  ByteWriter w = params(m);
  if ((mode & kStatePosition) != 0) w.f32(s.position_deg);
  if ((mode & kStateVelocity) != 0) w.f32(s.velocity_deg_s);
  if ((mode & kStateCurrent) != 0) w.f32(s.current_A);
  w.u8(s.flags);
  w.u8(s.error);
  return m;
}

bool decodeMovePos(const Message& m, float& position_deg) noexcept {
  if (m.d_len != 5 || m.body[0] != code(Command::kMovePos)) return false;
  position_deg = params(m).f32();
  return true;
}

bool decodeGetState(const Message& m, float& period_s, std::uint8_t& mode) noexcept {
  if (m.body[0] != code(Command::kGetState)) return false;
  // The period and the mode are both optional on the wire (a bare GET_STATE asks for the
  // module's default once); this implementation takes D-Len 1 as "once, position only".
  if (m.d_len == 1) {
    period_s = 0.0F;
    mode = kStatePosition;
    return true;
  }
  if (m.d_len != 6) return false;
  ByteReader r = params(m);
  period_s = r.f32();
  mode = r.u8();
  return true;
}

bool isOk(const Message& m, Command command) noexcept {
  return m.d_len == 3 && m.body[0] == code(command) && m.body[1] == kO && m.body[2] == kK;
}

bool decodeFailure(const Message& m, std::uint8_t& command, std::uint8_t& c) noexcept {
  if (m.d_len != 2) return false;
  command = m.body[0];
  c = m.body[1];
  return true;
}

bool decodeMovePosReply(const Message& m, float& time_s) noexcept {
  if (m.d_len != 5 || m.body[0] != code(Command::kMovePos)) return false;
  time_s = params(m).f32();
  return true;
}

bool decodeState(const Message& m, std::uint8_t mode, ModuleState& s) noexcept {
  if (m.body[0] != code(Command::kGetState) || m.d_len != stateDLen(mode)) return false;
  ModuleState r;
  ByteReader in = params(m);
  if ((mode & kStatePosition) != 0) r.position_deg = in.f32();
  if ((mode & kStateVelocity) != 0) r.velocity_deg_s = in.f32();
  if ((mode & kStateCurrent) != 0) r.current_A = in.f32();
  r.flags = in.u8();
  r.error = in.u8();
  s = r;
  return true;
}

// ---------------------------------------------------------------------------------------------

HandUriParse parseHandUri(std::string_view text, std::size_t channels) {
  HandUriParse r;
  const std::string scheme = uriScheme(text);
  const bool unix_socket = scheme == "smp+unix";
  auto fail = [&](std::string why) {
    r.ok = false;
    r.error = "bad URI '" + std::string(text) + "': " + std::move(why) +
              (unix_socket ? " (expected smp+unix://PATH?module=ID, e.g. "
                             "smp+unix:///tmp/sih.sock?module=12)"
                           : " (expected smp+can://INTERFACE?module=ID, e.g. "
                             "smp+can://can0?module=12, or smp+unix://PATH?module=ID)");
    return r;
  };
  if (scheme != "smp+can" && !unix_socket) return fail("scheme is not smp+can:// or smp+unix://");
  const DeviceUriParse parsed = parseDeviceUri(text);
  if (!parsed.ok) return fail(parsed.error);
  const DeviceUri& uri = parsed.uri;
  if (unix_socket) {
    if (!uri.host.empty() || uri.port) {
      return fail("host " + quotedPart(uri.host) +
                  ": the socket is a local path, the host stays empty (three slashes)");
    }
    if (uri.path.empty()) return fail("path: missing socket path");
    if (uri.path.size() > kMaxSocketPath) {
      return fail("path: longer than " + std::to_string(kMaxSocketPath) +
                  " bytes (a Unix socket address holds no more)");
    }
    if (const std::string why = checkQueryKeys(uri, {"module", "period_ms", "timeout_ms"});
        !why.empty()) {
      return fail(why);
    }
    r.uri.transport = HandUri::Transport::kUnix;
    r.uri.socket_path = uri.path;
  } else {
    // The authority is the SocketCAN interface: IFNAMSIZ allows 15 characters.
    if (uri.host.empty() || uri.host.size() > 15 || uri.host_is_ipv6 || uri.port) {
      return fail("host: the interface name must be 1..15 characters (letters, digits, _ - .)");
    }
    for (const std::string& why :
         {checkNoPath(uri), checkQueryKeys(uri, {"module", "period_ms", "timeout_ms"})}) {
      if (!why.empty()) return fail(why);
    }
    r.uri.interface = uri.host;
  }
  const std::string* module = uri.find("module");
  if (module == nullptr) return fail("module=ID is required");
  const std::uint32_t last = 256u - static_cast<std::uint32_t>(std::max<std::size_t>(channels, 1));
  const auto id = parseUriUnsigned(*module, 1, last);
  if (!id) {
    return fail("module must be an id 1.." + std::to_string(last) +
                " (channels are module .. module + " +
                std::to_string(channels == 0 ? 0 : channels - 1) + ")");
  }
  r.uri.first_module = static_cast<std::uint8_t>(*id);
  if (const std::string* v = uri.find("period_ms")) {
    const auto ms = parseUriUnsigned(*v, 1, 1000);
    if (!ms) return fail("period_ms must be 1..1000");
    r.uri.period_ms = *ms;
  }
  if (const std::string* v = uri.find("timeout_ms")) {
    const auto ms = parseUriUnsigned(*v, 1, 60000);
    if (!ms) return fail("timeout_ms must be 1..60000");
    r.uri.timeout_ms = *ms;
  }
  r.ok = true;
  return r;
}

}  // namespace hil::drivers::smp
