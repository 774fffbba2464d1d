#include "drivers/svh/svh_uri.hpp"

#include "drivers/device_uri.hpp"

namespace hil::drivers::svh {

SvhUriParse parseSvhUri(std::string_view text) {
  SvhUriParse r;
  auto fail = [&](std::string why) {
    r.error = "bad URI '" + std::string(text) + "': " + std::move(why) +
              " (expected svh://<serial device path>, e.g. svh:///dev/ttyUSB0)";
    return r;
  };
  if (uriScheme(text) != "svh") return fail("scheme is not svh://");
  const DeviceUriParse parsed = parseDeviceUri(text);
  if (!parsed.ok) return fail(parsed.error);
  const DeviceUri& uri = parsed.uri;
  if (!uri.host.empty() || uri.port) {
    return fail("host " + quotedPart(uri.host) +
                ": the SVH is a local serial device, the host stays empty (three slashes)");
  }
  if (uri.path.empty()) return fail("path: missing serial device path");
  if (const std::string why = checkQueryKeys(uri, {}); !why.empty()) return fail(why);
  r.path = uri.path;
  r.ok = true;
  return r;
}

}  // namespace hil::drivers::svh
