// libFuzzer target over the SMP frame parser (reassembly of fragmented messages), the message
// decoders and the hand URI parser (drivers/smp/smp_protocol.hpp). Build and run: see
// tests/fuzz/README.md. Not part of CTest.
//
// The input is cut into 16-byte struct can_frame records (the CAN_RAW wire unit; the last,
// short one is zero-padded) fed to a host-side and a module-side parser, and is also parsed as a
// URI. Checks beyond "no crash, no out-of-bounds access, no UB" (ASan/UBSan report those):
//   - every frame is accounted for exactly once: delivered as (the last part of) a message, held
//     as a fragment, or dropped, and the drops equal the sum of the rejection counters;
//   - a delivered message has 1 <= D-Len <= 64, zeros past D-Len, an id inside the parser's
//     range, and re-encodes to frames that a fresh parser turns into exactly the same message;
//   - decoders accept only their exact D-Len;
//   - an accepted URI has an interface and a module id that leaves room for every channel.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "drivers/smp/smp_protocol.hpp"

namespace smp = hil::drivers::smp;

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

void checkMessage(const smp::Message& m, smp::Origin origin, std::uint8_t first,
                  std::size_t count) {
  check(m.d_len >= 1 && m.d_len <= smp::kMaxDLen);
  for (std::size_t k = m.d_len; k < smp::kMaxDLen; ++k) check(m.body[k] == 0);
  check(m.module >= first && static_cast<std::size_t>(m.module - first) < count);
  if (origin == smp::Origin::kHost) check(m.origin == smp::Origin::kHost);
  if (origin != smp::Origin::kHost) check(m.origin != smp::Origin::kHost);

  std::array<can_frame, smp::kMaxFrames> frames{};
  const std::size_t n = smp::encodeMessage(m, frames);
  check(n == smp::framesFor(m.d_len) && n > 0);
  smp::FrameParser again(origin, first, count);
  smp::Message back;
  for (std::size_t k = 0; k < n; ++k) {
    const smp::FeedResult r = again.feed(frames[k], back);
    check(r == (k + 1 == n ? smp::FeedResult::kMessage : smp::FeedResult::kFragment));
  }
  check(back.module == m.module && back.origin == m.origin && back.d_len == m.d_len &&
        back.body == m.body);

  float f = 0;
  std::uint8_t a = 0;
  std::uint8_t b = 0;
  check(smp::decodeMovePos(m, f) == (m.d_len == 5 && m.body[0] == 0xB0));
  check(smp::decodeFailure(m, a, b) == (m.d_len == 2));
  smp::ModuleState s;
  for (std::uint8_t mode = 0; mode < 8; ++mode) {
    check(smp::decodeState(m, mode, s) == (m.body[0] == 0x95 && m.d_len == smp::stateDLen(mode)));
  }
  (void)smp::decodeGetState(m, f, a);
  (void)smp::isOk(m, smp::Command::kAck);
}

void run(const std::uint8_t* data, std::size_t size, smp::Origin origin) {
  constexpr std::uint8_t kFirst = 12;
  constexpr std::size_t kCount = 5;
  smp::FrameParser parser(origin, kFirst, kCount);
  std::uint64_t delivered = 0;
  std::uint64_t held = 0;
  std::uint64_t dropped = 0;
  std::uint64_t fed = 0;
  for (std::size_t at = 0; at < size; at += sizeof(can_frame)) {
    can_frame f{};
    std::memcpy(&f, data + at, std::min(sizeof f, size - at));
    smp::Message m;
    switch (parser.feed(f, m)) {
      case smp::FeedResult::kMessage:
        ++delivered;
        checkMessage(m, origin, kFirst, kCount);
        break;
      case smp::FeedResult::kFragment: ++held; break;
      case smp::FeedResult::kDropped: ++dropped; break;
    }
    ++fed;
  }
  const smp::ParserCounters& c = parser.counters();
  check(c.frames == fed);
  check(fed == delivered + held + dropped);
  check(dropped == c.foreign_id + c.bad_frame + c.bad_length + c.too_long + c.fragment_orphan +
                       c.fragment_broken);
  check(c.messages == delivered);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  run(data, size, smp::Origin::kHost);
  run(data, size, smp::Origin::kModule);
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const smp::HandUriParse u = smp::parseHandUri(text, 5);
  if (u.ok) {
    check(!u.uri.interface.empty() && u.uri.interface.size() <= 15);
    check(u.uri.first_module >= 1 && u.uri.first_module + 4 <= 255);
    check(u.uri.period_ms >= 1 && u.uri.period_ms <= 1000);
  } else {
    check(!u.error.empty());
  }
  return 0;
}
