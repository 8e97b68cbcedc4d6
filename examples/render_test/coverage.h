#pragma once
// What the example's render tests share beyond the library: the share of the image the surface
// covers. (Golden images are compared with the library's gim::vk::checkGolden.)
#include <cstddef>
#include <cstdint>

#include <gim/gim_render.h>

namespace rt {

// Share of pixels that differ from the background colour (bytes), 0..1.
inline double coverage(const gim::vk::Image& image, uint8_t r, uint8_t g, uint8_t b) {
  size_t covered = 0;
  for (size_t i = 0; i + 3 < image.rgba.size(); i += 4)
    covered += image.rgba[i] != r || image.rgba[i + 1] != g || image.rgba[i + 2] != b;
  return image.rgba.empty() ? 0.0 : double(covered) / double(image.rgba.size() / 4);
}

}  // namespace rt
