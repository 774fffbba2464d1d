// libFuzzer target over the SVH byte-stream frame parser and the payload decoders
// (drivers/svh/svh_protocol.hpp). Build and run: see tests/fuzz/README.md. Not part of CTest.
//
// The first input byte picks the size of the pieces the rest is fed in (1..256 bytes), so the
// fuzzer explores frames split across reads. Checks beyond "no crash, no out-of-bounds access,
// no UB" (ASan/UBSan report those):
//   - every byte is accounted for: garbage + bad_length + bad_checksum (each drops one byte)
//     + the sizes of the frames delivered + the bytes still pending == the bytes fed;
//   - a delivered frame has length <= 64, zero padding past its length, and re-encodes to
//     bytes that a fresh parser accepts as exactly the same frame, with no garbage;
//   - a decoder accepts a frame exactly when its payload is long enough;
//   - ticks <-> rad stays within the soft limits and >= 0 for any tick count / double.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>

#include "drivers/svh/svh_protocol.hpp"

namespace svh = hil::drivers::svh;

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

void checkFrame(const svh::Frame& f) {
  check(f.length <= svh::kMaxPayload);
  for (std::size_t i = f.length; i < svh::kMaxPayload; ++i) check(f.payload[i] == 0);

  std::array<std::uint8_t, svh::kFrameSize> bytes{};
  const std::size_t n = svh::encodeFrame(f, bytes);
  check(n == svh::kHeaderSize + f.length + svh::kTrailerSize);
  svh::StreamParser again;
  int count = 0;
  again.feed(std::span<const std::uint8_t>(bytes.data(), n), [&](const svh::Frame& g) {
    ++count;
    check(g.index == f.index && g.address == f.address && g.length == f.length &&
          g.payload == f.payload);
  });
  check(count == 1 && again.counters().garbage_bytes == 0 && again.pending() == 0);

  svh::FeedbackAll fa;
  check(svh::decodeFeedbackAll(f, fa) == (f.length >= svh::kFeedbackAllSize));
  svh::Feedback fb;
  check(svh::decodeFeedback(f, fb) == (f.length >= svh::kFeedbackSize));
  std::array<std::int32_t, svh::kChannels> targets{};
  check(svh::decodeTargetAll(f, targets) == (f.length >= svh::kTargetAllSize));
  svh::PositionSettings ps;
  check(svh::decodePositionSettings(f, ps) == (f.length >= svh::kSettingsSize));
  svh::CurrentSettings cs;
  check(svh::decodeCurrentSettings(f, cs) == (f.length >= svh::kSettingsSize));
  svh::ControllerState st;
  check(svh::decodeControllerState(f, st) == (f.length >= svh::kControllerStateSize));
  svh::EncoderScalings es;
  check(svh::decodeEncoderScalings(f, es) == (f.length >= svh::kEncoderScalingsSize));
  svh::FirmwareInfo fi;
  check(svh::decodeFirmwareInfo(f, fi) == (f.length >= svh::kFirmwareInfoSize));
  (void)svh::toString(static_cast<svh::Command>(f.command() <= 0x0C ? f.command() : 0));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t piece = static_cast<std::size_t>(data[0]) + 1;
  const std::span<const std::uint8_t> stream(data + 1, size - 1);

  svh::StreamParser parser;
  std::uint64_t framed_bytes = 0;
  for (std::size_t at = 0; at < stream.size(); at += piece) {
    const std::size_t n = std::min(piece, stream.size() - at);
    parser.feed(stream.subspan(at, n), [&](const svh::Frame& f) {
      framed_bytes += svh::kHeaderSize + f.length + svh::kTrailerSize;
      checkFrame(f);
    });
  }
  const svh::ParserCounters& c = parser.counters();
  check(c.garbage_bytes + c.bad_length + c.bad_checksum + framed_bytes + parser.pending() ==
        stream.size());
  check(parser.pending() < svh::kFrameSize);

  // Unit conversions on arbitrary numbers: ticks from the first 4 stream bytes, rad from 8.
  if (stream.size() >= 12) {
    std::int32_t ticks = 0;
    double rad = 0;
    std::memcpy(&ticks, stream.data(), 4);
    std::memcpy(&rad, stream.data() + 4, 8);
    for (const svh::ChannelSpec& spec : svh::kChannelSpecs) {
      const svh::SoftLimits l = svh::softLimitsFrom(ticks / 2, spec.home);  // no int overflow
      const std::int32_t t = svh::radToTicks(rad, l, spec.home);
      check(t >= l.min_ticks && t <= l.max_ticks);
      const double back = svh::ticksToRad(t, l, spec.home);
      check(std::isfinite(back) && back >= 0.0 && back <= spec.home.range_rad + 1e-9);
    }
  }
  return 0;
}
