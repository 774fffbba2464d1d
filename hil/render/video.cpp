#include "hil/render/video.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string_view>
#include <vector>

#include <fcntl.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace hil::render {

std::optional<std::filesystem::path> findFfmpeg() {
  const char* path = std::getenv("PATH");
  if (!path) return std::nullopt;
  std::string_view rest(path);
  while (true) {
    const std::size_t colon = rest.find(':');
    const std::string_view dir = rest.substr(0, colon);
    if (!dir.empty()) {
      const std::filesystem::path candidate = std::filesystem::path(dir) / "ffmpeg";
      if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    }
    if (colon == std::string_view::npos) break;
    rest.remove_prefix(colon + 1);
  }
  return std::nullopt;
}

struct VideoWriter::Impl {
  std::filesystem::path path;
  int width{0}, height{0};
  int fd{-1};
  pid_t pid{-1};
  int frames{0};
  bool failed{false};
  bool closed{false};
  std::string error;
};

VideoWriter::VideoWriter(const std::filesystem::path& path, int width, int height, double fps)
    : impl_(std::make_unique<Impl>()) {
  Impl& v = *impl_;
  if (width <= 0 || height <= 0 || width % 2 != 0 || height % 2 != 0 || !(fps > 0.0)) {
    throw RenderError("video: width and height must be even and positive, fps > 0");
  }
  const auto ffmpeg = findFfmpeg();
  if (!ffmpeg) throw RenderError("video: no ffmpeg on the PATH");
  v.path = path;
  v.width = width;
  v.height = height;
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
    throw RenderError(std::string("video: socketpair: ") + std::strerror(errno));
  }
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  const std::string rate = std::to_string(fps);
  const std::string out = path.string();
  std::vector<std::string> args{
      ffmpeg->string(), "-nostdin", "-loglevel", "error",   "-y",        "-f",         "rawvideo",
      "-pix_fmt",       "rgb24",    "-s",        size,      "-r",        rate,         "-i",
      "pipe:0",         "-an",      "-pix_fmt",  "yuv420p", "-movflags", "+faststart", out};
  // -nostdin only stops ffmpeg reading keyboard commands; the frames come on pipe:0.
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, sv[1], STDIN_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  const int rc = posix_spawn(&v.pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(sv[1]);
  if (rc != 0) {
    ::close(sv[0]);
    throw RenderError(std::string("video: cannot start ffmpeg: ") + std::strerror(rc));
  }
  v.fd = sv[0];
}

VideoWriter::~VideoWriter() {
  if (impl_ && !impl_->closed) (void)close();
}

bool VideoWriter::addFrame(const Image& frame) {
  Impl& v = *impl_;
  if (v.failed || v.closed) return false;
  if (frame.width != v.width || frame.height != v.height) {
    v.failed = true;
    v.error = "video: frame size differs from the video's";
    return false;
  }
  const auto* p = frame.rgb.data();
  std::size_t left = frame.rgb.size();
  while (left > 0) {
    // MSG_NOSIGNAL: if ffmpeg died, EPIPE here instead of SIGPIPE killing the run.
    const ssize_t n = ::send(v.fd, p, left, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      v.failed = true;
      v.error = std::string("video: ffmpeg stopped taking frames: ") + std::strerror(errno);
      return false;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  ++v.frames;
  return true;
}

bool VideoWriter::close() {
  Impl& v = *impl_;
  if (v.closed) return !v.failed;
  v.closed = true;
  if (v.fd >= 0) ::close(v.fd);
  v.fd = -1;
  int status = 0;
  while (v.pid > 0 && ::waitpid(v.pid, &status, 0) < 0 && errno == EINTR) {}
  if (!v.failed && !(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
    v.failed = true;
    v.error = WIFEXITED(status)
                  ? "video: ffmpeg exited with status " + std::to_string(WEXITSTATUS(status))
                  : "video: ffmpeg was killed";
  }
  if (v.failed) {
    std::error_code ignored;
    std::filesystem::remove(v.path, ignored);
  }
  return !v.failed;
}

const std::string& VideoWriter::error() const noexcept { return impl_->error; }
int VideoWriter::frames() const noexcept { return impl_->frames; }

}  // namespace hil::render
