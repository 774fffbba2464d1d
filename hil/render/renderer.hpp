// An offscreen OpenGL renderer on OSMesa: no display, no GPU (Mesa's software rasteriser). It
// draws a Scene through a Camera (camera.hpp says where a point lands) with one directional
// light at the eye (a headlight: a face seen straight on shows its own colour exactly; one seen
// at angle theta shows colour x (0.35 + 0.65 cos theta)), a depth buffer and no anti-aliasing, so
// pixel tests can be worked out by hand.
//
// One Renderer owns one OSMesa context and its frame buffer; it makes the context current on the
// calling thread for each render, so it may be used from any one thread at a time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "hil/render/camera.hpp"
#include "hil/render/scene.hpp"

namespace hil::render {

class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// 8-bit RGB, top row first, 3 bytes per pixel.
struct Image {
  int width{0};
  int height{0};
  std::vector<std::uint8_t> rgb;

  [[nodiscard]] Rgb at(int column, int row) const noexcept {
    const std::size_t i = (static_cast<std::size_t>(row) * static_cast<std::size_t>(width) +
                           static_cast<std::size_t>(column)) *
                          3U;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

struct RenderOptions {
  bool contacts{true};          ///< draw the scene's contact marks
  double force_scale{0.004};    ///< arrow length per newton [m/N]
  double max_arrow{0.25};       ///< [m]
  double min_arrow_force{0.5};  ///< [N] no arrow below (a dot only)
};

class Renderer {
 public:
  /// @throws RenderError when OSMesa cannot create a context (the message says why).
  Renderer(int width, int height);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  [[nodiscard]] int width() const noexcept;
  [[nodiscard]] int height() const noexcept;
  /// GL_RENDERER of the context, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  [[nodiscard]] std::string rendererName() const;

  /// Draws the scene and returns the frame. @throws RenderError if the context is lost.
  [[nodiscard]] Image render(const Scene& scene, const Camera& camera,
                             const RenderOptions& options = {});
  /// The same into `out` (reuses its storage).
  void render(const Scene& scene, const Camera& camera, const RenderOptions& options, Image& out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hil::render
