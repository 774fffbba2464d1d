// MP4 video through the `ffmpeg` program, when one is on the PATH: frames are streamed to it as
// raw RGB over a socket (so a crashed ffmpeg gives an error, not SIGPIPE) and it encodes
// H.264 in yuv420p, which browsers play. Without ffmpeg nothing is written and available() says
// so; the report then simply has no video.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "hil/render/renderer.hpp"

namespace hil::render {

/// The ffmpeg executable found on PATH, if any.
[[nodiscard]] std::optional<std::filesystem::path> findFfmpeg();

class VideoWriter {
 public:
  /// Starts ffmpeg writing `path` (width and height even, fps > 0).
  /// @throws RenderError if ffmpeg is missing or cannot be started.
  VideoWriter(const std::filesystem::path& path, int width, int height, double fps);
  ~VideoWriter();  ///< closes (and waits for ffmpeg) if close() was not called
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// Sends one frame (must match the size given). False once ffmpeg has gone away.
  bool addFrame(const Image& frame);
  /// Ends the stream and waits for ffmpeg. True if every frame was taken and ffmpeg exited 0;
  /// otherwise error() says why and the file is removed.
  bool close();
  [[nodiscard]] const std::string& error() const noexcept;
  [[nodiscard]] int frames() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hil::render
