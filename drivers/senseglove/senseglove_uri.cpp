#include "drivers/senseglove/senseglove_uri.hpp"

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

GloveUriParse parseGloveUri(std::string_view uri) {
  constexpr std::string_view kScheme = "senseglove://";
  if (uri.substr(0, kScheme.size()) != kScheme) {
    return fail("expected senseglove://right or senseglove://left");
  }
  std::string_view rest = uri.substr(kScheme.size());
  std::string_view query;
  if (const std::size_t q = rest.find('?'); q != std::string_view::npos) {
    query = rest.substr(q + 1);
    if (query.empty()) return fail("empty query after '?'");
    rest = rest.substr(0, q);
  }
  if (!rest.empty() && rest.back() == '/') rest.remove_suffix(1);
  GloveUriParse result;
  if (rest == "right") {
    result.endpoint.right_handed = true;
  } else if (rest == "left") {
    result.endpoint.right_handed = false;
  } else {
    return fail("expected right or left after senseglove://, got '" + std::string(rest) + "'");
  }
  bool seen_port = false;
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view{} : query.substr(amp + 1);
    const std::size_t eq = pair.find('=');
    if (eq == std::string_view::npos) return fail("expected key=value, got '" + std::string(pair) + "'");
    const std::string_view key = pair.substr(0, eq);
    const std::string_view value = pair.substr(eq + 1);
    if (key != "port") return fail("unknown key '" + std::string(key) + "' (expected port)");
    if (seen_port) return fail("port given twice");
    seen_port = true;
    if (value.substr(0, 5) != "/dev/" || value.size() == 5) {
      return fail("port=" + std::string(value) + ": expected a device path such as /dev/ttyACM0");
    }
    result.endpoint.port = std::string(value);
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
