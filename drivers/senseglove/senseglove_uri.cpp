#include "drivers/senseglove/senseglove_uri.hpp"

#include "drivers/device_uri.hpp"

#include <glob.h>
#include <grp.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace hil::drivers::senseglove {

namespace {

GloveUriParse fail(std::string why) {
  GloveUriParse r;
  r.error = std::move(why);
  return r;
}

/// "group 'dialout'" of the device file, or "" if stat fails.
std::string ownerGroup(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "";
  const group* g = ::getgrgid(st.st_gid);
  return g ? std::string(g->gr_name) : std::to_string(st.st_gid);
}

}  // namespace

GloveUriParse parseGloveUri(std::string_view text) {
  if (uriScheme(text) != "senseglove") {
    return fail("expected senseglove://right or senseglove://left");
  }
  const DeviceUriParse parsed = parseDeviceUri(text);
  if (!parsed.ok) return fail(parsed.error);
  const DeviceUri& uri = parsed.uri;
  GloveUriParse result;
  if (uri.host == "right" && !uri.port) {
    result.endpoint.right_handed = true;
  } else if (uri.host == "left" && !uri.port) {
    result.endpoint.right_handed = false;
  } else {
    return fail("host: expected right or left after senseglove://, got " +
                quotedPart(text.substr(13, text.find_first_of("/?", 13) - 13)));
  }
  for (const std::string& why : {checkNoPath(uri), checkQueryKeys(uri, {"port"})}) {
    if (!why.empty()) return fail(why);
  }
  if (const std::string* port = uri.find("port")) {
    if (port->substr(0, 5) != "/dev/" || port->size() == 5) {
      return fail("port=" + *port + ": expected a device path such as /dev/ttyACM0");
    }
    result.endpoint.port = *port;
  }
  result.ok = true;
  return result;
}

SerialCheck checkSerialAccess(const std::vector<std::string>& paths, bool required,
                              AccessFn access_fn) {
  SerialCheck result;
  std::string denied;
  bool usable = false;
  for (const std::string& path : paths) {
    if (access_fn(path.c_str(), R_OK | W_OK) == 0) {
      usable = true;
      continue;
    }
    const int err = errno;
    if (err == EACCES || err == EPERM) {
      const std::string group = ownerGroup(path);
      if (!denied.empty()) denied += ", ";
      denied += path + (group.empty() ? "" : " (group '" + group + "')");
    } else if (required) {
      result.ok = false;
      result.error = path + ": " + std::strerror(err) + " (is the glove plugged in?)";
      return result;
    }
  }
  if (!denied.empty() && (required || !usable)) {
    result.ok = false;
    result.error = "no permission to open " + denied +
                   ": add yourself to the dialout group (sudo usermod -aG dialout $USER), then "
                   "log out and in again";
  }
  return result;
}

std::vector<std::string> usbSerialPorts() {
  std::vector<std::string> ports;
  glob_t g{};
  if (::glob("/dev/ttyACM*", 0, nullptr, &g) == 0) {
    for (std::size_t i = 0; i < g.gl_pathc; ++i) ports.emplace_back(g.gl_pathv[i]);
  }
  ::globfree(&g);
  return ports;
}

}  // namespace hil::drivers::senseglove
