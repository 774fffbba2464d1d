// libFuzzer target for the FCI protocol-5 decoders (hil/devices/fci_wire.hpp): the input is fed
// as the TCP byte stream the server's framing walks (request after request, each decoded by its
// command's decoder), and as one UDP datagram (a RobotCommand). Aborts when the framing accepts
// a request whose size is not its command's, walks past the input, calls a valid header bad,
// or when the datagram decoder accepts a size other than 370 bytes or misreads the message id.
// Build and run: tests/fuzz/README.md.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>

#include "hil/devices/fci_wire.hpp"

namespace fci = hil::devices::fci;

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

void decodeRequest(const fci::Header& h, fci::Payload p) {
  std::array<double, 16> doubles{};
  switch (static_cast<fci::Command>(h.command)) {
    case fci::Command::kConnect: (void)fci::decodeConnect(p); break;
    case fci::Command::kMove: (void)fci::decodeMove(p); break;
    case fci::Command::kGetCartesianLimit: (void)fci::decodeInt32(p); break;
    case fci::Command::kSetCollisionBehavior: (void)fci::decodeCollisionBehavior(p); break;
    case fci::Command::kSetJointImpedance:
      fci::decodeDoubles(p, std::span<double>(doubles.data(), 7));
      break;
    case fci::Command::kSetCartesianImpedance:
      fci::decodeDoubles(p, std::span<double>(doubles.data(), 6));
      break;
    case fci::Command::kSetGuidingMode: (void)fci::decodeGuidingMode(p); break;
    case fci::Command::kSetEEToK:
    case fci::Command::kSetNEToEE: fci::decodeDoubles(p, doubles); break;
    case fci::Command::kSetLoad: (void)fci::decodeLoad(p); break;
    case fci::Command::kSetFilters:
      fci::decodeDoubles(p, std::span<double>(doubles.data(), 5));
      break;
    case fci::Command::kLoadModelLibrary: (void)fci::decodeLoadModelLibrary(p); break;
    case fci::Command::kStopMove:
    case fci::Command::kAutomaticErrorRecovery: check(p.empty()); break;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The TCP stream.
  std::span<const std::uint8_t> rest(data, size);
  for (;;) {
    const fci::Framing f = fci::frameRequest(rest);
    if (f.kind == fci::Framing::Kind::kIncomplete) {
      check(rest.size() < fci::kHeaderSize || rest.size() < f.header.size);
      break;
    }
    if (f.kind == fci::Framing::Kind::kBad) {
      check(f.header.command >= fci::kCommandCount ||
            f.header.size != fci::kHeaderSize + fci::kRequestPayload[f.header.command]);
      break;
    }
    check(f.header.command < fci::kCommandCount);
    check(f.header.size == fci::kHeaderSize + fci::kRequestPayload[f.header.command]);
    check(f.header.size <= rest.size());
    decodeRequest(f.header, rest.subspan(fci::kHeaderSize, f.header.size - fci::kHeaderSize));
    rest = rest.subspan(f.header.size);
  }

  // One datagram.
  fci::WireCommand c;
  const bool accepted = fci::decodeCommand(std::span<const std::uint8_t>(data, size), c);
  check(accepted == (size == fci::kCommandSize));
  if (accepted) {
    std::uint64_t id = 0;
    for (std::size_t i = 0; i < 8; ++i) id |= std::uint64_t{data[i]} << (8 * i);
    check(c.message_id == id);
    check(c.motion_generation_finished == (data[313] != 0));
  }
  return 0;
}
