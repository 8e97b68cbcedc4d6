#pragma once
// Golden-image checks for render tests (gim's own and other projects'): compare a rendered image
// with a reviewed PNG, leave the evidence beside the golden when they differ, regenerate on
// request. Works on gim::vk::Image only: no device needed.
#include <string>

#include "vk/renderer.h"

namespace gim::vk {

struct GoldenOptions {
  double minPsnr = 40.0;  // dB over RGB (compareImages); identical images are +infinity
  int maxAbsDiff = 255;   // largest per-channel difference allowed (255: no limit)
};

struct GoldenResult {
  bool passed = false;
  bool updated = false;  // GIM_UPDATE_GOLDEN=1 wrote the rendered image as the golden
  double psnr = 0.0;     // against the golden; 0 when there was none of the same size
  int maxAbsDiff = 0;
  std::string message;   // one line: the golden, the figures, the files written
};

// Compares `rendered` with the PNG at `goldenPath`:
//  - passes when the golden exists, has the rendered size, PSNR >= minPsnr and the largest
//    channel difference <= maxAbsDiff;
//  - otherwise fails and writes <stem>.actual.png (the rendered image) and, for a golden of the
//    same size, <stem>.diff.png (differenceImage) beside the golden, naming them in the message;
//  - with the environment variable GIM_UPDATE_GOLDEN=1 it writes `rendered` as the golden and
//    fails (reporting the PSNR to the previous golden), so that an updating run never passes as
//    a test run: review the new golden, then rerun without the variable.
// Throws gim::Error(Io) when a PNG cannot be read or written.
GoldenResult checkGolden(const std::string& goldenPath, const Image& rendered, const GoldenOptions& options = {});

// Per channel |a - b| x 4 (clamped), alpha opaque: differences stand out on black.
// Throws gim::Error(InvalidArgument) when the sizes differ.
Image differenceImage(const Image& a, const Image& b);

// "<dir>/<stem>.<what>.png" beside `goldenPath` ("dir/cube.png", "actual" -> "dir/cube.actual.png").
std::string besideGolden(const std::string& goldenPath, const std::string& what);

}  // namespace gim::vk
