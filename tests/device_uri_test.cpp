// The common device-URI grammar (drivers/device_uri.hpp): every part taken apart as RFC 3986
// reads it, and every rejection naming the part that is wrong. Expected values are written out
// by hand from the URI text.
#include "drivers/device_uri.hpp"

#include <gtest/gtest.h>

#include "drivers/svh/svh_uri.hpp"

namespace hil::drivers {
namespace {

TEST(DeviceUri, TakesEveryPartApart) {
  const DeviceUriParse p = parseDeviceUri("HeXe://sensor-1.lab:5000/x/y?rate=500&filter=15");
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(p.uri.scheme, "hexe");  // schemes are case-insensitive
  EXPECT_EQ(p.uri.host, "sensor-1.lab");
  EXPECT_FALSE(p.uri.host_is_ipv6);
  ASSERT_TRUE(p.uri.port);
  EXPECT_EQ(*p.uri.port, 5000);
  EXPECT_EQ(p.uri.path, "/x/y");
  ASSERT_EQ(p.uri.query.size(), 2u);
  EXPECT_EQ(p.uri.query[0].first, "rate");
  EXPECT_EQ(p.uri.query[0].second, "500");
  EXPECT_EQ(p.uri.query[1].first, "filter");
  ASSERT_NE(p.uri.find("filter"), nullptr);
  EXPECT_EQ(*p.uri.find("filter"), "15");
  EXPECT_EQ(p.uri.find("timeout_ms"), nullptr);
}

TEST(DeviceUri, EmptyHostIpv6TrailingSlashAndSchemeCharacters) {
  DeviceUriParse p = parseDeviceUri("svh:///dev/ttyUSB0");
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(p.uri.host, "");
  EXPECT_EQ(p.uri.path, "/dev/ttyUSB0");
  EXPECT_FALSE(p.uri.port);

  p = parseDeviceUri("netft://[fe80::1:2]:49153/");
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_TRUE(p.uri.host_is_ipv6);
  EXPECT_EQ(p.uri.host, "fe80::1:2");
  EXPECT_EQ(*p.uri.port, 49153);
  EXPECT_EQ(p.uri.path, "");  // a lone trailing slash is no path

  p = parseDeviceUri("smp+can://can_0?module=12");
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(p.uri.scheme, "smp+can");
  EXPECT_EQ(p.uri.host, "can_0");  // '_' is allowed by the grammar, refused by checkHostName
  EXPECT_EQ(checkHostName(p.uri), "invalid character in host 'can_0'");

  p = parseDeviceUri("fci://robot?cutoff_hz=");  // an empty value is a value
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(*p.uri.find("cutoff_hz"), "");
}

TEST(DeviceUri, RejectionsNameThePart) {
  struct Case {
    const char* uri;
    const char* error;  // the whole message
  };
  const Case cases[] = {
      {"", "scheme: expected scheme://..., got ''"},
      {"host:80", "scheme: expected scheme://..., got 'host:80'"},
      {"1x://host", "scheme: expected scheme://..., got '1x://host'"},
      {"he_xe://host", "scheme: expected scheme://..., got 'he_xe://host'"},
      {"hexe://ho st", "host: invalid character in host 'ho st'"},
      {"hexe://[::1", "host: unterminated IPv6 literal in '[::1'"},
      {"hexe://[]", "host: empty IPv6 literal"},
      {"hexe://[::g]", "host: invalid character in IPv6 literal '::g'"},
      {"hexe://[::1]x", "host: unexpected 'x' after host"},
      {"hexe://host:", "port '' is not a number in 1..65535"},
      {"hexe://host:0", "port '0' is not a number in 1..65535"},
      {"hexe://host:65536", "port '65536' is not a number in 1..65535"},
      {"hexe://host:+5", "port '+5' is not a number in 1..65535"},
      {"hexe://host:1:2", "port '1:2' is not a number in 1..65535"},
      {"hexe://host?", "query: empty query after '?'"},
      {"hexe://host?a=1&", "query: trailing '&'"},
      {"hexe://host?a", "query item 'a' is not key=value"},
      {"hexe://host?=1", "query item '=1' is not key=value"},
      {"hexe://host?a=1&&b=2", "query item '' is not key=value"},
      {"hexe://host?a=1&a=2", "query: a given twice"},
  };
  for (const Case& c : cases) {
    const DeviceUriParse p = parseDeviceUri(c.uri);
    EXPECT_FALSE(p.ok) << c.uri;
    EXPECT_EQ(p.error, c.error) << c.uri;
  }
  const std::string long_host = "hexe://" + std::string(254, 'a');
  EXPECT_EQ(parseDeviceUri(long_host).error, "host: longer than 253 characters");
  EXPECT_TRUE(parseDeviceUri("hexe://" + std::string(253, 'a')).ok);
}

TEST(DeviceUri, RuleHelpers) {
  const DeviceUri uri = parseDeviceUri("x://h/p?rate=1&speed=2").uri;
  EXPECT_EQ(checkQueryKeys(uri, {"rate", "speed"}), "");
  EXPECT_EQ(checkQueryKeys(uri, {"rate", "filter"}),
            "unknown query key 'speed' (known: rate, filter)");
  EXPECT_EQ(checkQueryKeys(uri, {}), "unknown query key 'rate' (this device takes no query)");
  EXPECT_EQ(checkNoPath(uri), "unexpected path '/p'");
  EXPECT_EQ(checkHostName(uri), "");
  EXPECT_EQ(checkHostName(parseDeviceUri("x://?a=1").uri), "missing host");
  EXPECT_EQ(checkHostName(parseDeviceUri("x://[::1]").uri), "");

  EXPECT_EQ(parseUriUnsigned("1000", 1, 1000), 1000u);
  EXPECT_FALSE(parseUriUnsigned("1001", 1, 1000));
  EXPECT_FALSE(parseUriUnsigned("0", 1, 1000));
  EXPECT_FALSE(parseUriUnsigned("", 0, 1000));
  EXPECT_FALSE(parseUriUnsigned("-1", 0, 1000));
  EXPECT_FALSE(parseUriUnsigned("12ab", 0, 1000));
  EXPECT_FALSE(parseUriUnsigned("99999999999", 0, 0xffffffffu));  // overflows uint32
  EXPECT_EQ(parseUriNumber("1.5"), 1.5);
  EXPECT_EQ(parseUriNumber("1e6"), 1e6);
  EXPECT_FALSE(parseUriNumber("inf"));
  EXPECT_FALSE(parseUriNumber("nan"));
  EXPECT_FALSE(parseUriNumber("1.5x"));
  EXPECT_FALSE(parseUriNumber(""));

  EXPECT_EQ(uriScheme("SMP+CAN://can0"), "smp+can");
  EXPECT_EQ(uriScheme("sim"), "");
}

TEST(SvhUri, PathOnly) {
  svh::SvhUriParse p = svh::parseSvhUri("svh:///dev/ttyUSB0");
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(p.path, "/dev/ttyUSB0");
  const char* expected_tail = " (expected svh://<serial device path>, e.g. svh:///dev/ttyUSB0)";
  EXPECT_EQ(svh::parseSvhUri("svh://").error,
            std::string("bad URI 'svh://': path: missing serial device path") + expected_tail);
  EXPECT_EQ(svh::parseSvhUri("svh://dev/ttyUSB0").error,
            std::string("bad URI 'svh://dev/ttyUSB0': host 'dev': the SVH is a local serial "
                        "device, the host stays empty (three slashes)") +
                expected_tail);
  EXPECT_EQ(svh::parseSvhUri("serial:///dev/x").error,
            std::string("bad URI 'serial:///dev/x': scheme is not svh://") + expected_tail);
  EXPECT_EQ(svh::parseSvhUri("svh:///dev/x?baud=9600").error,
            std::string("bad URI 'svh:///dev/x?baud=9600': unknown query key 'baud' (this device "
                        "takes no query)") +
                expected_tail);
}

}  // namespace
}  // namespace hil::drivers
