// libFuzzer target over the RDT record and request parsers and the sensor URI parser
// (drivers/rdt/rdt_protocol.hpp). Build and run: see tests/fuzz/README.md. Not part of CTest.
//
// Checks beyond "no crash, no out-of-bounds read, no UB" (ASan/UBSan report those):
//   - a parser accepts exactly the sizes the format has (36-byte records, 8-byte requests);
//   - an accepted record re-encodes to the same bytes; an accepted request too;
//   - scaling an accepted record gives finite values within the int32 range / counts_per_unit;
//   - a URI either parses with a host and a port in 1..65535, or is rejected with a reason.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <string_view>

#include "drivers/rdt/rdt_protocol.hpp"

namespace rdt = hil::drivers::rdt;

namespace {
void check(bool ok) {
  if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);

  rdt::Record record;
  const rdt::ParseResult r = rdt::parseRecord(bytes, record);
  check((r == rdt::ParseResult::kOk) == (size == rdt::kRecordSize));
  if (r == rdt::ParseResult::kOk) {
    std::array<std::uint8_t, rdt::kRecordSize> again{};
    rdt::encodeRecord(record, again);
    check(std::memcmp(again.data(), data, size) == 0);
    for (const rdt::Scaling& scaling : {rdt::kHexEScaling, rdt::kNetFtScaling}) {
      const std::array<double, 6> S_F = rdt::toWrench(record, scaling);
      for (double v : S_F) check(std::isfinite(v) && std::fabs(v) <= 2147483648.0 / 10000.0);
      const std::array<std::int32_t, 6> counts = rdt::toCounts(S_F, scaling);
      check(counts == record.counts);  // counts -> units -> counts is lossless
    }
  }

  rdt::Request request;
  const rdt::ParseResult q = rdt::parseRequest(bytes, request);
  if (q == rdt::ParseResult::kOk) {
    check(size == rdt::kRequestSize);
    std::array<std::uint8_t, rdt::kRequestSize> again{};
    rdt::encodeRequest(request, again);
    check(std::memcmp(again.data(), data, size) == 0);
  }

  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const rdt::UriParse uri = rdt::parseUri(text);
  if (uri.ok) {
    check(!uri.endpoint.host.empty() && uri.endpoint.port >= 1 && uri.error.empty());
    check(uri.endpoint.scaling.counts_per_force > 0 && uri.endpoint.scaling.counts_per_torque > 0);
    if (uri.endpoint.rate_hz) check(rdt::ratePeriodMs(*uri.endpoint.rate_hz).has_value());
  } else {
    check(!uri.error.empty());
  }
  return 0;
}
