#include "vk/golden.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "core/error.h"

namespace gim::vk {

namespace {

bool updateRequested() {
  const char* value = std::getenv("GIM_UPDATE_GOLDEN");
  return value && std::string(value) == "1";
}

}  // namespace

std::string besideGolden(const std::string& goldenPath, const std::string& what) {
  const std::filesystem::path golden(goldenPath);
  return (golden.parent_path() / (golden.stem().string() + "." + what + ".png")).string();
}

Image differenceImage(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height || a.rgba.size() != b.rgba.size())
    throw Error(ErrorKind::InvalidArgument, "differenceImage: sizes differ (" + std::to_string(a.width) + "x" +
                                                std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                                                std::to_string(b.height) + ")");
  Image d{a.width, a.height, std::vector<uint8_t>(a.rgba.size())};
  for (size_t i = 0; i < d.rgba.size(); ++i)
    d.rgba[i] = i % 4 == 3 ? 255 : uint8_t(std::min(255, 4 * std::abs(int(a.rgba[i]) - int(b.rgba[i]))));
  return d;
}

GoldenResult checkGolden(const std::string& goldenPath, const Image& rendered, const GoldenOptions& options) {
  GoldenResult result;
  std::ostringstream msg;
  msg << goldenPath << ": ";
  const bool exists = std::filesystem::is_regular_file(goldenPath);
  const Image golden = exists ? readPng(goldenPath) : Image{};
  const bool sameSize = exists && golden.width == rendered.width && golden.height == rendered.height;
  if (sameSize) {
    const ImageDiff diff = compareImages(rendered, golden);
    result.psnr = diff.psnr;
    result.maxAbsDiff = diff.maxAbsDiff;
  }
  if (updateRequested()) {
    writePng(goldenPath, rendered);
    result.updated = true;
    msg << "updated (GIM_UPDATE_GOLDEN=1)";
    if (sameSize) msg << ", PSNR to the previous golden " << result.psnr << " dB";
    msg << ": review it, then rerun without GIM_UPDATE_GOLDEN";
    result.message = msg.str();
    return result;
  }
  const std::string actual = besideGolden(goldenPath, "actual");
  if (!exists) {
    writePng(actual, rendered);
    msg << "no golden image; wrote " << actual << " (GIM_UPDATE_GOLDEN=1 makes the rendered image the golden)";
    result.message = msg.str();
    return result;
  }
  if (!sameSize) {
    writePng(actual, rendered);
    msg << "golden is " << golden.width << "x" << golden.height << ", rendered " << rendered.width << "x"
        << rendered.height << "; wrote " << actual;
    result.message = msg.str();
    return result;
  }
  msg << "PSNR " << result.psnr << " dB (at least " << options.minPsnr << "), max difference " << result.maxAbsDiff
      << " (at most " << options.maxAbsDiff << ")";
  result.passed = result.psnr >= options.minPsnr && result.maxAbsDiff <= options.maxAbsDiff;
  if (!result.passed) {
    const std::string diff = besideGolden(goldenPath, "diff");
    writePng(actual, rendered);
    writePng(diff, differenceImage(rendered, golden));
    msg << "; wrote " << actual << " and " << diff;
  }
  result.message = msg.str();
  return result;
}

}  // namespace gim::vk
