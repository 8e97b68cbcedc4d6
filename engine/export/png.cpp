#include "export/internal.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "core/error.h"

namespace gim::exporter {

std::string encodePng(const Rgba8Image& image, const std::string& what) {
  if (image.width <= 0 || image.height <= 0 || image.rgba.size() != size_t(image.width) * size_t(image.height) * 4)
    throw Error(ErrorKind::InvalidArgument, what + ": image of " + std::to_string(image.width) + " x " +
                                                std::to_string(image.height) + " has " +
                                                std::to_string(image.rgba.size()) + " bytes");
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput proxy(bytes);
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create("png");
  if (!out || !out->supports("ioproxy")) throw Error(ErrorKind::Io, what + ": OpenImageIO cannot write PNG to memory");
  OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
  spec.attribute("png:compressionLevel", 9);
  spec.attribute("oiio:UnassociatedAlpha", 1);  // the bytes are straight alpha: keep them
  if (!out->set_ioproxy(&proxy) || !out->open("memory.png", spec) ||
      !out->write_image(OIIO::TypeDesc::UINT8, image.rgba.data()) || !out->close()) {
    const std::string message = out->geterror();
    throw Error(ErrorKind::Io, what + ": cannot encode PNG" + (message.empty() ? "" : ": " + message.substr(0, message.find('\n'))));
  }
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace gim::exporter
