#pragma once
// An RGBA8 picture, top row first, and writing it as a PNG.
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

namespace topocoll::render {

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  ///< height rows of width pixels, top row first
};

/// Writes width x height RGBA8 pixels (top row first) as an RGB PNG, or RGBA when
/// `alpha`. zlib level 1 with the SUB filter: a 1080p frame takes tens of
/// milliseconds, where libpng's defaults take half a second for a 10 % smaller
/// file. Written to a temporary name and renamed: no half-written file. IoError
/// naming the path.
void save_png(std::span<const std::uint8_t> rgba, int width, int height, const std::filesystem::path& path,
              bool alpha = false);
inline void save_png(const Image& image, const std::filesystem::path& path, bool alpha = false) {
  save_png(image.rgba, image.width, image.height, path, alpha);
}
/// Reads a PNG written by save_png (or any 8-bit RGB/RGBA PNG) as RGBA8.
Image load_png(const std::filesystem::path& path);

}  // namespace topocoll::render
