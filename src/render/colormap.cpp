// Colormaps as evenly spaced stops, linearly interpolated in sRGB: the stops are the
// published colours of matplotlib's perceptually uniform maps at t = 0, 1/9, ..., 1.
#include <algorithm>
#include <cmath>
#include <map>

#include "core/check.hpp"
#include "topocoll/render/renderer.hpp"

namespace topocoll::render {

namespace {

using Stops = std::vector<std::array<int, 3>>;

const std::map<std::string, Stops>& maps() {
  static const std::map<std::string, Stops> m{
      {"viridis",
       {{0x44, 0x01, 0x54},
        {0x48, 0x28, 0x78},
        {0x3e, 0x4a, 0x89},
        {0x31, 0x68, 0x8e},
        {0x26, 0x82, 0x8e},
        {0x1f, 0x9e, 0x89},
        {0x35, 0xb7, 0x79},
        {0x6e, 0xce, 0x58},
        {0xb5, 0xde, 0x2b},
        {0xfd, 0xe7, 0x25}}},
      {"plasma",
       {{0x0d, 0x08, 0x87},
        {0x46, 0x03, 0x9f},
        {0x72, 0x01, 0xa8},
        {0x9c, 0x17, 0x9e},
        {0xbd, 0x37, 0x86},
        {0xd8, 0x57, 0x6b},
        {0xed, 0x79, 0x53},
        {0xfb, 0x9f, 0x3a},
        {0xfd, 0xca, 0x26},
        {0xf0, 0xf9, 0x21}}},
      {"coolwarm",
       {{0x3b, 0x4c, 0xc0},
        {0x7b, 0x9f, 0xf9},
        {0xc0, 0xd4, 0xf5},
        {0xf2, 0xcb, 0xb7},
        {0xee, 0x84, 0x68},
        {0xb4, 0x04, 0x26}}},
      {"gray", {{0, 0, 0}, {255, 255, 255}}},
  };
  return m;
}

}  // namespace

std::vector<std::string> colormaps() {
  std::vector<std::string> out;
  for (const auto& [name, _] : maps()) out.push_back(name);
  return out;
}

Rgba colormap(const std::string& name, double t) {
  const auto it = maps().find(name);
  if (it == maps().end()) {
    std::string all;
    for (const auto& n : colormaps()) all += (all.empty() ? "" : ", ") + n;
    TC_FAIL(ValueError, "unknown colormap '" << name << "' (" << all << ")");
  }
  const Stops& s = it->second;
  const double x = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * static_cast<double>(s.size() - 1);
  const std::size_t i = std::min(static_cast<std::size_t>(x), s.size() - 2);
  const double f = x - static_cast<double>(i);
  Rgba out{0, 0, 0, 255};
  for (int c = 0; c < 3; ++c)
    out[static_cast<std::size_t>(c)] = static_cast<std::uint8_t>(
        std::lround((1 - f) * s[i][static_cast<std::size_t>(c)] + f * s[i + 1][static_cast<std::size_t>(c)]));
  return out;
}

}  // namespace topocoll::render
