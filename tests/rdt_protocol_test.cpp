// RDT wire format and sensor URI against bytes written out by hand from the format
// (shared/reference/devices.md section 4): big-endian, request = u16 0x1234, u16 command,
// u32 data; record = u32 rdt_sequence, u32 ft_sequence, u32 status, 6 x i32 counts.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "drivers/rdt/rdt_protocol.hpp"

namespace hil::drivers::rdt {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes bytesOf(const std::array<std::uint8_t, kRequestSize>& a) { return Bytes(a.begin(), a.end()); }

TEST(RdtRequest, EncodesEachCommandBigEndian) {
  EXPECT_EQ(bytesOf(encodeRequest(Command::kStartRealtime, 0)),
            (Bytes{0x12, 0x34, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00}));
  EXPECT_EQ(bytesOf(encodeRequest(Command::kStartRealtime, 0x01020304)),
            (Bytes{0x12, 0x34, 0x00, 0x02, 0x01, 0x02, 0x03, 0x04}));
  EXPECT_EQ(bytesOf(encodeRequest(Command::kStopStreaming, 0)),
            (Bytes{0x12, 0x34, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}));
  EXPECT_EQ(bytesOf(encodeRequest(Command::kStartBuffered, 10)),
            (Bytes{0x12, 0x34, 0x00, 0x03, 0x00, 0x00, 0x00, 0x0A}));
  EXPECT_EQ(bytesOf(encodeRequest(Command::kStartMultiUnit, 0)),
            (Bytes{0x12, 0x34, 0x00, 0x04, 0x00, 0x00, 0x00, 0x00}));
  EXPECT_EQ(bytesOf(encodeRequest(Command::kResetThresholdLatch, 0)),
            (Bytes{0x12, 0x34, 0x00, 0x41, 0x00, 0x00, 0x00, 0x00}));
  EXPECT_EQ(bytesOf(encodeRequest(Command::kSetSoftwareBias, kBiasOn)),
            (Bytes{0x12, 0x34, 0x00, 0x42, 0x00, 0x00, 0x00, 0xFF}));
  EXPECT_EQ(bytesOf(encodeRequest(Command::kSetSoftwareBias, kBiasOff)),
            (Bytes{0x12, 0x34, 0x00, 0x42, 0x00, 0x00, 0x00, 0x00}));
  // Filter 15 Hz is code 4; rate 500 Hz is a 2 ms period.
  EXPECT_EQ(bytesOf(encodeRequest(Command::kSetFilter, static_cast<std::uint32_t>(Filter::k15Hz))),
            (Bytes{0x12, 0x34, 0x00, 0x81, 0x00, 0x00, 0x00, 0x04}));
  EXPECT_EQ(bytesOf(encodeRequest(Command::kSetRate, *ratePeriodMs(500))),
            (Bytes{0x12, 0x34, 0x00, 0x82, 0x00, 0x00, 0x00, 0x02}));
}

TEST(RdtRequest, ParsesWhatTheSensorReceives) {
  const Bytes b{0x12, 0x34, 0x00, 0x82, 0x00, 0x00, 0x03, 0xE8};  // rate, period 1000 ms
  Request r;
  ASSERT_EQ(parseRequest(b, r), ParseResult::kOk);
  EXPECT_EQ(r.header, 0x1234);
  EXPECT_EQ(r.command, Command::kSetRate);
  EXPECT_EQ(r.data, 1000u);
}

TEST(RdtRequest, RejectsMalformedRequests) {
  Request r;
  r.data = 77;  // sentinel: a rejected request must leave `out` alone
  EXPECT_EQ(parseRequest(Bytes{}, r), ParseResult::kTooShort);
  EXPECT_EQ(parseRequest(Bytes{0x12, 0x34, 0x00, 0x02, 0x00, 0x00, 0x00}, r),
            ParseResult::kTooShort);
  EXPECT_EQ(parseRequest(Bytes{0x12, 0x34, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00, 0x00}, r),
            ParseResult::kTooLong);
  EXPECT_EQ(parseRequest(Bytes{0x34, 0x12, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00}, r),
            ParseResult::kBadHeader);  // little-endian header
  EXPECT_EQ(r.data, 77u);
  EXPECT_EQ(parseRequest(Bytes{0x12, 0x34, 0x00, 0x99, 0x00, 0x00, 0x00, 0x05}, r),
            ParseResult::kUnknownCommand);
  EXPECT_EQ(static_cast<std::uint16_t>(r.command), 0x0099);
  // Decimal 42 (0x2A) is the misprint devices.md warns about, not the bias command.
  EXPECT_EQ(parseRequest(Bytes{0x12, 0x34, 0x00, 0x2A, 0x00, 0x00, 0x00, 0x00}, r),
            ParseResult::kUnknownCommand);
}

// rdt_sequence 0x01020304, ft_sequence 0x0A0B0C0D, status 0x80010000 (ATI monitor warning),
// Fx = 10000, Fy = -20000 (0xFFFFB1E0), Fz = INT32_MAX, Tx = 100000 (0x000186A0),
// Ty = -1, Tz = INT32_MIN.
const Bytes kRecordBytes{
    0x01, 0x02, 0x03, 0x04,  //
    0x0A, 0x0B, 0x0C, 0x0D,  //
    0x80, 0x01, 0x00, 0x00,  //
    0x00, 0x00, 0x27, 0x10,  //
    0xFF, 0xFF, 0xB1, 0xE0,  //
    0x7F, 0xFF, 0xFF, 0xFF,  //
    0x00, 0x01, 0x86, 0xA0,  //
    0xFF, 0xFF, 0xFF, 0xFF,  //
    0x80, 0x00, 0x00, 0x00,  //
};

TEST(RdtRecord, ParsesHandWrittenBytes) {
  ASSERT_EQ(kRecordBytes.size(), kRecordSize);
  Record r;
  ASSERT_EQ(parseRecord(kRecordBytes, r), ParseResult::kOk);
  EXPECT_EQ(r.rdt_sequence, 0x01020304u);
  EXPECT_EQ(r.ft_sequence, 0x0A0B0C0Du);
  EXPECT_EQ(r.status, 0x80010000u);
  EXPECT_EQ(r.counts[0], 10000);
  EXPECT_EQ(r.counts[1], -20000);
  EXPECT_EQ(r.counts[2], std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(r.counts[3], 100000);
  EXPECT_EQ(r.counts[4], -1);
  EXPECT_EQ(r.counts[5], std::numeric_limits<std::int32_t>::min());
}

TEST(RdtRecord, EncodesToTheSameBytes) {
  Record r;
  r.rdt_sequence = 0x01020304;
  r.ft_sequence = 0x0A0B0C0D;
  r.status = 0x80010000;
  r.counts = {10000,  -20000, std::numeric_limits<std::int32_t>::max(),
              100000, -1,     std::numeric_limits<std::int32_t>::min()};
  std::array<std::uint8_t, kRecordSize> out{};
  encodeRecord(r, out);
  EXPECT_EQ(Bytes(out.begin(), out.end()), kRecordBytes);
}

TEST(RdtRecord, RejectsEveryOtherSizeAndLeavesTheOutputAlone) {
  int rejected = 0;
  int too_short = 0;
  int too_long = 0;
  for (std::size_t n = 0; n <= 2 * kRecordSize + 1; ++n) {
    if (n == kRecordSize) continue;
    Bytes b(n, 0xAB);
    Record r;
    r.rdt_sequence = 42;
    const ParseResult p = parseRecord(b, r);
    EXPECT_NE(p, ParseResult::kOk) << n << " bytes";
    EXPECT_EQ(r.rdt_sequence, 42u) << n << " bytes";
    rejected += p != ParseResult::kOk;
    too_short += p == ParseResult::kTooShort;
    too_long += p == ParseResult::kTooLong;
  }
  EXPECT_EQ(rejected, 73);   // 0..73 bytes without 36
  EXPECT_EQ(too_short, 36);  // 0..35
  EXPECT_EQ(too_long, 37);   // 37..73 (two records in one datagram are not realtime mode)
}

TEST(RdtScaling, HexEAndNetFtCountsPerUnit) {
  Record r;
  ASSERT_EQ(parseRecord(kRecordBytes, r), ParseResult::kOk);
  // HEX-E: 10000 counts/N, 100000 counts/Nm.
  const auto hex = toWrench(r, kHexEScaling);
  EXPECT_DOUBLE_EQ(hex[0], 1.0);
  EXPECT_DOUBLE_EQ(hex[1], -2.0);
  EXPECT_DOUBLE_EQ(hex[2], 2147483647.0 / 10000.0);
  EXPECT_DOUBLE_EQ(hex[3], 1.0);
  EXPECT_DOUBLE_EQ(hex[4], -1e-5);
  EXPECT_DOUBLE_EQ(hex[5], -2147483648.0 / 100000.0);
  // Net F/T default: 1e6 counts per unit.
  const auto ati = toWrench(r, kNetFtScaling);
  EXPECT_DOUBLE_EQ(ati[0], 0.01);
  EXPECT_DOUBLE_EQ(ati[1], -0.02);
  EXPECT_DOUBLE_EQ(ati[3], 0.1);
  EXPECT_DOUBLE_EQ(ati[4], -1e-6);
}

TEST(RdtScaling, CountsRoundToNearestAndSaturate) {
  const auto c = toCounts({1.23456, -1.23456, 1e6, -1e6, std::nan(""), 0.000004}, kHexEScaling);
  EXPECT_EQ(c[0], 12346);  // 12345.6 rounds up
  EXPECT_EQ(c[1], -12346);
  EXPECT_EQ(c[2], std::numeric_limits<std::int32_t>::max());  // 1e10 counts saturate
  EXPECT_EQ(c[3], std::numeric_limits<std::int32_t>::min());  // -1e6 Nm * 1e5 = -1e11 too
  EXPECT_EQ(c[4], 0);                                         // NaN
  EXPECT_EQ(c[5], 0);                                         // 0.4 counts
}

TEST(RdtRate, OnlyWholeMillisecondPeriods) {
  EXPECT_EQ(ratePeriodMs(1000), 1u);
  EXPECT_EQ(ratePeriodMs(500), 2u);
  EXPECT_EQ(ratePeriodMs(100), 10u);
  EXPECT_EQ(ratePeriodMs(1), 1000u);
  EXPECT_FALSE(ratePeriodMs(0));
  EXPECT_FALSE(ratePeriodMs(300));  // 3.33 ms
  EXPECT_FALSE(ratePeriodMs(2000));
}

TEST(RdtFilter, TableFromDevicesMd) {
  EXPECT_EQ(filterFromCutoff(15.0), Filter::k15Hz);
  EXPECT_EQ(filterFromCutoff(1.5), Filter::k1_5Hz);
  EXPECT_EQ(static_cast<std::uint32_t>(Filter::k1_5Hz), 6u);
  EXPECT_DOUBLE_EQ(cutoffHz(Filter::k150Hz), 150.0);
  EXPECT_FALSE(filterFromCutoff(20.0));
}

TEST(RdtUri, ParsesTheDocumentedForms) {
  {
    const UriParse p = parseUri("hexe://192.168.1.1");
    ASSERT_TRUE(p.ok) << p.error;
    EXPECT_EQ(p.endpoint.flavor, Flavor::kHexE);
    EXPECT_EQ(p.endpoint.host, "192.168.1.1");
    EXPECT_EQ(p.endpoint.port, 49152);
    EXPECT_DOUBLE_EQ(p.endpoint.scaling.counts_per_force, 10000.0);
    EXPECT_DOUBLE_EQ(p.endpoint.scaling.counts_per_torque, 100000.0);
    EXPECT_FALSE(p.endpoint.rate_hz);
    EXPECT_FALSE(p.endpoint.filter);
  }
  {
    const UriParse p = parseUri("hexe://127.0.0.1:5000/?rate=500&filter=15&timeout_ms=50");
    ASSERT_TRUE(p.ok) << p.error;
    EXPECT_EQ(p.endpoint.port, 5000);
    EXPECT_EQ(p.endpoint.rate_hz, 500u);
    EXPECT_EQ(p.endpoint.filter, Filter::k15Hz);
    EXPECT_EQ(p.endpoint.timeout_ms, 50u);
  }
  {
    const UriParse p = parseUri(
        "NETFT://ft-sensor.local?counts_per_force=1e6&counts_per_torque=250000"
        "&filter=none");
    ASSERT_TRUE(p.ok) << p.error;
    EXPECT_EQ(p.endpoint.flavor, Flavor::kNetFt);
    EXPECT_EQ(p.endpoint.host, "ft-sensor.local");
    EXPECT_DOUBLE_EQ(p.endpoint.scaling.counts_per_force, 1e6);
    EXPECT_DOUBLE_EQ(p.endpoint.scaling.counts_per_torque, 250000.0);
    EXPECT_EQ(p.endpoint.filter, Filter::kNone);
  }
  {
    const UriParse p = parseUri("netft://[::1]:49153?filter=1.5");
    ASSERT_TRUE(p.ok) << p.error;
    EXPECT_EQ(p.endpoint.host, "::1");
    EXPECT_EQ(p.endpoint.port, 49153);
    EXPECT_DOUBLE_EQ(p.endpoint.scaling.counts_per_force, 1e6);
    EXPECT_EQ(p.endpoint.filter, Filter::k1_5Hz);
  }
}

TEST(RdtUri, RejectsBadUrisSayingWhy) {
  struct Case {
    const char* uri;
    const char* says;
  };
  const Case cases[] = {
      {"", "expected hexe://"},
      {"192.168.1.1", "expected hexe://"},
      {"http://host", "unknown scheme 'http'"},
      {"hexe://", "missing host"},
      {"hexe://:49152", "missing host"},
      {"hexe://ho st", "invalid character in host"},
      {"hexe://host:", "port ''"},
      {"hexe://host:0", "port '0'"},
      {"hexe://host:65536", "port '65536'"},
      {"hexe://host:12ab", "port '12ab'"},
      {"hexe://host:-1", "port '-1'"},
      {"hexe://host/path", "unexpected path"},
      {"hexe://[::1", "unterminated IPv6"},
      {"hexe://[]", "empty IPv6"},
      {"hexe://[::1]x", "unexpected 'x'"},
      {"hexe://host?", "empty query"},
      {"hexe://host?rate", "not key=value"},
      {"hexe://host?=5", "not key=value"},
      {"hexe://host?rate=500&", "trailing '&'"},
      {"hexe://host?rate=300", "rate '300'"},
      {"hexe://host?rate=0", "rate '0'"},
      {"hexe://host?rate=2000", "rate '2000'"},
      {"hexe://host?rate=500&rate=100", "rate given twice"},
      {"hexe://host?filter=20", "filter '20'"},
      {"hexe://host?counts_per_force=-5", "counts_per_force '-5'"},
      {"hexe://host?counts_per_torque=0", "counts_per_torque '0'"},
      {"hexe://host?counts_per_torque=inf", "counts_per_torque 'inf'"},
      {"hexe://host?timeout_ms=0", "timeout_ms '0'"},
      {"hexe://host?speed=500", "unknown query key 'speed'"},
  };
  for (const Case& c : cases) {
    const UriParse p = parseUri(c.uri);
    EXPECT_FALSE(p.ok) << c.uri;
    EXPECT_NE(p.error.find(c.says), std::string::npos)
        << "URI '" << c.uri << "' gave '" << p.error << "', expected it to say '" << c.says << "'";
  }
}

}  // namespace
}  // namespace hil::drivers::rdt
