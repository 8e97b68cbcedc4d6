#pragma once
// Golden-image check for render tests, on gim::vk::compareImages / readPng / writePng.
// (The same semantics as the checkGolden the renderer library is asked to provide; until then a
// project keeps this file.)
//
// checkGolden(goldenPath, rendered, minPsnr):
//  - passes when the golden PNG exists, has the rendered size and PSNR(rendered, golden) over RGB
//    is at least minPsnr dB (identical images: +infinity);
//  - on failure writes <stem>.actual.png (the rendered image) and <stem>.diff.png (per channel
//    |rendered - golden| x 4, opaque) beside the golden and says so in the message;
//  - with the environment variable GIM_UPDATE_GOLDEN=1 it writes the rendered image as the new
//    golden and still fails (after reporting the difference to the previous golden), so an
//    updating run never passes as a test run.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <gim/gim_render.h>

namespace rt {

struct GoldenResult {
  bool passed = false;
  std::string message;  // one line
};

inline gim::vk::Image differenceImage(const gim::vk::Image& a, const gim::vk::Image& b) {
  gim::vk::Image d{a.width, a.height, std::vector<uint8_t>(a.rgba.size())};
  for (size_t i = 0; i < d.rgba.size(); ++i)
    d.rgba[i] = i % 4 == 3 ? 255 : uint8_t(std::min(255, 4 * std::abs(int(a.rgba[i]) - int(b.rgba[i]))));
  return d;
}

inline GoldenResult checkGolden(const std::string& goldenPath, const gim::vk::Image& rendered, double minPsnr) {
  namespace fs = std::filesystem;
  const fs::path golden(goldenPath);
  // "dir/name.png" -> "dir/name.actual.png", "dir/name.diff.png".
  const auto beside = [&](const char* what) {
    return (golden.parent_path() / (golden.stem().string() + "." + what + ".png")).string();
  };
  std::ostringstream msg;
  const bool exists = fs::exists(golden);
  const char* update = std::getenv("GIM_UPDATE_GOLDEN");
  if (update && std::string(update) == "1") {
    msg << "updated " << goldenPath << " (GIM_UPDATE_GOLDEN=1)";
    if (exists) {
      const gim::vk::Image old = gim::vk::readPng(goldenPath);
      if (old.width == rendered.width && old.height == rendered.height)
        msg << ", PSNR to the previous golden " << gim::vk::compareImages(rendered, old).psnr << " dB";
    }
    gim::vk::writePng(goldenPath, rendered);
    msg << ": review it, then rerun without GIM_UPDATE_GOLDEN";
    return {false, msg.str()};
  }
  if (!exists) {
    gim::vk::writePng(beside("actual"), rendered);
    msg << goldenPath << ": no golden image; wrote " << beside("actual") << " (GIM_UPDATE_GOLDEN=1 makes it the golden)";
    return {false, msg.str()};
  }
  const gim::vk::Image expected = gim::vk::readPng(goldenPath);
  if (expected.width != rendered.width || expected.height != rendered.height) {
    gim::vk::writePng(beside("actual"), rendered);
    msg << goldenPath << ": golden is " << expected.width << "x" << expected.height << ", rendered "
        << rendered.width << "x" << rendered.height << "; wrote " << beside("actual");
    return {false, msg.str()};
  }
  const gim::vk::ImageDiff diff = gim::vk::compareImages(rendered, expected);
  msg << goldenPath << ": PSNR " << diff.psnr << " dB (>= " << minPsnr << "), max difference " << diff.maxAbsDiff;
  if (diff.psnr >= minPsnr) return {true, msg.str()};
  gim::vk::writePng(beside("actual"), rendered);
  gim::vk::writePng(beside("diff"), differenceImage(rendered, expected));
  msg << "; wrote " << beside("actual") << " and " << beside("diff");
  return {false, msg.str()};
}

// Share of pixels that differ from the background colour (bytes), 0..1.
inline double coverage(const gim::vk::Image& image, uint8_t r, uint8_t g, uint8_t b) {
  size_t covered = 0;
  for (size_t i = 0; i + 3 < image.rgba.size(); i += 4)
    covered += image.rgba[i] != r || image.rgba[i + 1] != g || image.rgba[i + 2] != b;
  return image.rgba.empty() ? 0.0 : double(covered) / double(image.rgba.size() / 4);
}

}  // namespace rt
