// PNG files of rendered frames, through libpng.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "hil/render/renderer.hpp"

namespace hil::render {

/// The image as an 8-bit RGB PNG (zlib level `compression`, 0..9; 3 is fast and within a few
/// per cent of 9 for these flat-shaded frames). @throws RenderError from libpng.
[[nodiscard]] std::string encodePng(const Image& image, int compression = 3);
/// Reads an 8-bit RGB or RGBA PNG (alpha dropped). @throws RenderError on anything else.
[[nodiscard]] Image decodePng(std::string_view bytes);
/// encodePng, written atomically (hil/util/text.hpp).
void writePng(const std::filesystem::path& path, const Image& image);
/// RFC 4648 base64 (for data: URIs).
[[nodiscard]] std::string base64(std::string_view bytes);

}  // namespace hil::render
