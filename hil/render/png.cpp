#include "hil/render/png.hpp"

#include <csetjmp>
#include <cstring>

#include <png.h>

#include "hil/util/text.hpp"

namespace hil::render {

namespace {

// libpng reports errors by longjmp. The functions that call setjmp keep only trivially
// destructible locals between setjmp and the libpng calls (everything owned lives in the
// caller), so a longjmp skips no destructor.

struct WriteTarget {
  std::string* out;
};

void writeBytes(png_structp png, png_bytep data, png_size_t length) {
  auto* t = static_cast<WriteTarget*>(png_get_io_ptr(png));
  t->out->append(reinterpret_cast<const char*>(data), length);
}
void flushNothing(png_structp /*png*/) {}

struct ErrorText {
  char text[256];
};

void onError(png_structp png, png_const_charp message) {
  auto* e = static_cast<ErrorText*>(png_get_error_ptr(png));
  std::strncpy(e->text, message ? message : "unknown error", sizeof(e->text) - 1);
  e->text[sizeof(e->text) - 1] = '\0';
  png_longjmp(png, 1);
}
void onWarning(png_structp /*png*/, png_const_charp /*message*/) {}

/// 0 on success; on failure the message is in `error`.
int encodeRaw(const Image& image, int compression, std::string& out, png_bytep* rows,
              ErrorText& error) {
  WriteTarget target{&out};
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &error, onError, onWarning);
  if (!png) return 1;
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, info ? &info : nullptr);
    return 1;
  }
  png_set_write_fn(png, &target, writeBytes, flushNothing);
  png_set_compression_level(png, compression);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
               static_cast<png_uint_32>(image.height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return 0;
}

struct ReadSource {
  const unsigned char* data;
  std::size_t size;
  std::size_t at;
};

void readBytes(png_structp png, png_bytep data, png_size_t length) {
  auto* s = static_cast<ReadSource*>(png_get_io_ptr(png));
  if (s->size - s->at < length) png_error(png, "PNG data truncated");
  std::memcpy(data, s->data + s->at, length);
  s->at += length;
}

/// Reads the header, then (rows non-null) the pixels. 0 on success.
int decodeRaw(ReadSource& src, Image& image, std::vector<png_bytep>* rows, bool& rgba,
              ErrorText& error, bool header_only) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &error, onError, onWarning);
  if (!png) return 1;
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
    return 1;
  }
  png_set_read_fn(png, &src, readBytes);
  png_read_info(png, info);
  const png_byte type = png_get_color_type(png, info);
  if (png_get_bit_depth(png, info) != 8 ||
      (type != PNG_COLOR_TYPE_RGB && type != PNG_COLOR_TYPE_RGB_ALPHA)) {
    std::strncpy(error.text, "not an 8-bit RGB or RGBA PNG", sizeof(error.text) - 1);
    png_destroy_read_struct(&png, &info, nullptr);
    return 1;
  }
  image.width = static_cast<int>(png_get_image_width(png, info));
  image.height = static_cast<int>(png_get_image_height(png, info));
  rgba = type == PNG_COLOR_TYPE_RGB_ALPHA;
  if (!header_only) {
    png_read_image(png, rows->data());
    png_read_end(png, nullptr);
  }
  png_destroy_read_struct(&png, &info, nullptr);
  return 0;
}

}  // namespace

std::string encodePng(const Image& image, int compression) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() !=
          static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3U) {
    throw RenderError("png: image size and pixel data do not match");
  }
  std::vector<png_bytep> rows(static_cast<std::size_t>(image.height));
  for (int y = 0; y < image.height; ++y) {
    // libpng takes non-const row pointers but only reads them when writing.
    rows[static_cast<std::size_t>(y)] =
        const_cast<png_bytep>(image.rgb.data() + static_cast<std::size_t>(y) *
                                                     static_cast<std::size_t>(image.width) * 3U);
  }
  std::string out;
  out.reserve(image.rgb.size() / 8);
  ErrorText error{};
  if (encodeRaw(image, compression, out, rows.data(), error) != 0) {
    throw RenderError(std::string("png: ") + error.text);
  }
  return out;
}

Image decodePng(std::string_view bytes) {
  ReadSource src{reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), 0};
  Image header;
  bool rgba = false;
  ErrorText error{};
  if (decodeRaw(src, header, nullptr, rgba, error, true) != 0) {
    throw RenderError(std::string("png: ") + error.text);
  }
  const std::size_t w = static_cast<std::size_t>(header.width);
  const std::size_t h = static_cast<std::size_t>(header.height);
  const std::size_t channels = rgba ? 4U : 3U;
  std::vector<unsigned char> raw(w * h * channels);
  std::vector<png_bytep> rows(h);
  for (std::size_t y = 0; y < h; ++y) rows[y] = raw.data() + y * w * channels;
  src.at = 0;
  Image image;
  if (decodeRaw(src, image, &rows, rgba, error, false) != 0) {
    throw RenderError(std::string("png: ") + error.text);
  }
  image.rgb.resize(w * h * 3U);
  for (std::size_t i = 0; i < w * h; ++i) {
    for (std::size_t c = 0; c < 3; ++c) image.rgb[3 * i + c] = raw[channels * i + c];
  }
  return image;
}

void writePng(const std::filesystem::path& path, const Image& image) {
  util::writeFileAtomically(path, encodePng(image));
}

std::string base64(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = static_cast<unsigned>(static_cast<unsigned char>(bytes[i])) << 16U |
                       static_cast<unsigned>(static_cast<unsigned char>(bytes[i + 1])) << 8U |
                       static_cast<unsigned>(static_cast<unsigned char>(bytes[i + 2]));
    out += kAlphabet[(v >> 18U) & 63U];
    out += kAlphabet[(v >> 12U) & 63U];
    out += kAlphabet[(v >> 6U) & 63U];
    out += kAlphabet[v & 63U];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    unsigned v = static_cast<unsigned>(static_cast<unsigned char>(bytes[i])) << 16U;
    if (rest == 2) v |= static_cast<unsigned>(static_cast<unsigned char>(bytes[i + 1])) << 8U;
    out += kAlphabet[(v >> 18U) & 63U];
    out += kAlphabet[(v >> 12U) & 63U];
    out += rest == 2 ? kAlphabet[(v >> 6U) & 63U] : '=';
    out += '=';
  }
  return out;
}

}  // namespace hil::render
