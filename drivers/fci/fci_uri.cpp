#include "drivers/fci/fci_uri.hpp"

#include "drivers/device_uri.hpp"

namespace hil::drivers::fci {

namespace {

FciUriParse fail(std::string why) {
  FciUriParse r;
  r.error = std::move(why);
  return r;
}

}  // namespace

FciUriParse parseFciUri(std::string_view text) {
  if (uriScheme(text) != "fci") return fail("expected fci://HOST[?...]");
  const DeviceUriParse parsed = parseDeviceUri(text);
  if (!parsed.ok) return fail(parsed.error);
  const DeviceUri& uri = parsed.uri;
  if (uri.host.empty()) return fail("missing host (expected fci://HOST, e.g. fci://172.16.0.2)");
  if (uri.port) {
    return fail("port " + quotedPart(std::to_string(*uri.port)) +
                ": FCI uses fixed ports (TCP 1337 and its UDP stream), give only the host");
  }
  for (const std::string& why : {checkHostName(uri), checkNoPath(uri),
                                 checkQueryKeys(uri, {"realtime", "limit_rate", "cutoff_hz"})}) {
    if (!why.empty()) return fail(why);
  }

  FciUriParse result;
  FciEndpoint& ep = result.endpoint;
  ep.host = uri.host;
  if (const std::string* v = uri.find("realtime")) {
    if (*v == "enforce") {
      ep.realtime_enforce = true;
    } else if (*v == "ignore") {
      ep.realtime_enforce = false;
    } else {
      return fail("realtime=" + *v + ": expected enforce or ignore");
    }
  }
  if (const std::string* v = uri.find("limit_rate")) {
    if (*v == "on") {
      ep.limit_rate = true;
    } else if (*v == "off") {
      ep.limit_rate = false;
    } else {
      return fail("limit_rate=" + *v + ": expected on or off");
    }
  }
  if (const std::string* v = uri.find("cutoff_hz")) {
    // libfranka's lowpassFilter accepts (0, 1000]; below 10 Hz a torque command lags by more
    // than 16 ms, which no controller of this bench is designed for.
    const auto hz = parseUriNumber(*v);
    if (!hz || *hz < 10.0 || *hz > kCutoffOffHz) {
      return fail("cutoff_hz=" + *v + ": expected a number in 10..1000");
    }
    ep.cutoff_hz = *hz;
  }
  result.ok = true;
  return result;
}

}  // namespace hil::drivers::fci
