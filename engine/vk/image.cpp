#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>

#include <OpenImageIO/imageio.h>

#include "core/error.h"
#include "vk/renderer.h"

namespace gim::vk {

ImageDiff compareImages(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height || a.rgba.size() != b.rgba.size())
    throw Error(ErrorKind::InvalidArgument, "compareImages: sizes differ (" + std::to_string(a.width) + "x" +
                                                std::to_string(a.height) + " vs " + std::to_string(b.width) + "x" +
                                                std::to_string(b.height) + ")");
  ImageDiff diff;
  double squared = 0.0;
  size_t channels = 0;
  for (size_t i = 0; i < a.rgba.size(); ++i) {
    int d = std::abs(int(a.rgba[i]) - int(b.rgba[i]));
    diff.maxAbsDiff = std::max(diff.maxAbsDiff, d);
    if (i % 4 == 3) continue;
    squared += double(d) * d;
    ++channels;
  }
  double mse = channels ? squared / double(channels) : 0.0;
  diff.psnr = mse == 0.0 ? std::numeric_limits<double>::infinity() : 10.0 * std::log10(255.0 * 255.0 / mse);
  return diff;
}

void writePng(const std::string& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0 || image.rgba.size() != size_t(image.width) * size_t(image.height) * 4)
    throw Error(ErrorKind::InvalidArgument, path + ": image to write is empty or inconsistent");
  // The temporary keeps the .png extension so OpenImageIO picks the PNG writer.
  std::filesystem::path target(path);
  std::filesystem::path temp = target;
  temp.replace_filename(std::string(".").append(target.filename().string()).append(".tmp.png"));
  {
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create("png");
    if (!out) throw Error(ErrorKind::Io, path + ": OpenImageIO has no PNG writer");
    OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
    if (!out->open(temp.string(), spec) || !out->write_image(OIIO::TypeDesc::UINT8, image.rgba.data()) ||
        !out->close()) {
      std::string message = out->geterror();
      message = message.substr(0, message.find('\n'));
      // The temporary is ours, not the caller's: messages name the path as given.
      for (const std::string& name : {temp.string(), temp.filename().string()})
        for (size_t at = message.find(name); at != std::string::npos; at = message.find(name, at + path.size()))
          message.replace(at, name.size(), path);
      std::error_code ignored;
      std::filesystem::remove(temp, ignored);
      throw Error(ErrorKind::Io, path + ": cannot write PNG" + (message.empty() ? "" : ": " + message));
    }
  }
  std::error_code error;
  std::filesystem::rename(temp, target, error);
  if (error) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    throw Error(ErrorKind::Io, path + ": cannot write PNG: " + error.message());
  }
}

Image readPng(const std::string& path) {
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path);
  if (!in) throw Error(ErrorKind::Io, path + ": cannot read image");
  const OIIO::ImageSpec& spec = in->spec();
  Image image;
  image.width = spec.width;
  image.height = spec.height;
  if (spec.nchannels != 4 || spec.width <= 0 || spec.height <= 0)
    throw Error(ErrorKind::Format, path + ": expected an RGBA image");
  image.rgba.resize(size_t(spec.width) * size_t(spec.height) * 4);
  if (!in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, image.rgba.data()))
    throw Error(ErrorKind::Io, path + ": cannot read image pixels");
  return image;
}

}  // namespace gim::vk
