#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <memory>

#include "core/atomic_path.hpp"
#include "core/check.hpp"
#include "topocoll/render/image.hpp"

namespace topocoll::render {

namespace {

struct File {
  std::FILE* f = nullptr;
  ~File() {
    if (f) std::fclose(f);
  }
};

/// libpng reports errors through longjmp; the message is kept to throw after it.
struct PngErrors {
  std::string message;
  static void error(png_structp png, png_const_charp text) {
    static_cast<PngErrors*>(png_get_error_ptr(png))->message = text;
    png_longjmp(png, 1);
  }
  static void warning(png_structp, png_const_charp) {}
};

}  // namespace

void save_png(std::span<const std::uint8_t> rgba, int width, int height, const std::filesystem::path& path,
              bool alpha) {
  TC_REQUIRE(width > 0 && height > 0, ValueError, "save_png: size " << width << " x " << height);
  TC_REQUIRE(rgba.size() == static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4,
             ValueError,
             "save_png: " << rgba.size() << " bytes for " << width << " x " << height << " RGBA pixels");
  core::AtomicPath target(path);
  {
    File out;
    out.f = std::fopen(target.temporary().c_str(), "wb");
    TC_REQUIRE(out.f, IoError, path.string() << ": cannot write the PNG");
    PngErrors errors;
    png_structp png =
        png_create_write_struct(PNG_LIBPNG_VER_STRING, &errors, PngErrors::error, PngErrors::warning);
    TC_REQUIRE(png, IoError, path.string() << ": libpng could not start");
    png_infop info = png_create_info_struct(png);
    std::vector<std::uint8_t> row(static_cast<std::size_t>(width) * (alpha ? 4 : 3));
    if (setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, &info);
      TC_FAIL(IoError, path.string() << ": writing the PNG failed: " << errors.message);
    }
    png_init_io(png, out.f);
    png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
                 alpha ? PNG_COLOR_TYPE_RGBA : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    // zlib level 1 and the SUB filter: ~6x faster than libpng's defaults for frames.
    png_set_compression_level(png, 1);
    png_set_filter(png, 0, PNG_FILTER_SUB);
    png_write_info(png, info);
    for (int y = 0; y < height; ++y) {
      const std::uint8_t* src =
          rgba.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width) * 4;
      if (alpha) {
        png_write_row(png, src);
        continue;
      }
      for (int x = 0; x < width; ++x)
        for (int c = 0; c < 3; ++c)
          row[static_cast<std::size_t>(3 * x + c)] = src[static_cast<std::size_t>(4 * x + c)];
      png_write_row(png, row.data());
    }
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    TC_REQUIRE(std::fflush(out.f) == 0, IoError, path.string() << ": writing the PNG failed");
  }
  target.commit();
}

Image load_png(const std::filesystem::path& path) {
  File in;
  in.f = std::fopen(path.c_str(), "rb");
  TC_REQUIRE(in.f, IoError, path.string() << ": cannot open the PNG");
  PngErrors errors;
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, &errors, PngErrors::error, PngErrors::warning);
  TC_REQUIRE(png, IoError, path.string() << ": libpng could not start");
  png_infop info = png_create_info_struct(png);
  Image image;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    TC_FAIL(IoError, path.string() << ": not a readable PNG: " << errors.message);
  }
  png_init_io(png, in.f);
  png_read_info(png, info);
  png_set_expand(png);
  png_set_strip_16(png);
  png_set_gray_to_rgb(png);
  png_set_add_alpha(png, 0xFF, PNG_FILLER_AFTER);
  png_read_update_info(png, info);
  image.width = static_cast<int>(png_get_image_width(png, info));
  image.height = static_cast<int>(png_get_image_height(png, info));
  const std::size_t stride = static_cast<std::size_t>(image.width) * 4;
  image.rgba.resize(stride * static_cast<std::size_t>(image.height));
  for (int y = 0; y < image.height; ++y)
    png_read_row(png, image.rgba.data() + stride * static_cast<std::size_t>(y), nullptr);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return image;
}

}  // namespace topocoll::render
