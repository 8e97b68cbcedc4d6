#pragma once
// The .gim.exr file: one multi-channel OpenEXR image (through OpenImageIO), readable by
// `oiiotool --info`. See docs/format.md. Writes are atomic and deterministic (same image, same
// bytes); the reader checks everything and throws gim::Error(Format) naming the file and problem.
#include <string>

#include "gimage/gimage.h"

namespace gim {

inline constexpr int kFormatVersion = 1;

void writeGeometryImage(const std::string& path, const GeometryImage& image);
GeometryImage readGeometryImage(const std::string& path);

}  // namespace gim
