#pragma once
// Internal to export: helpers the glTF writer and flattenScene share.
#include <string>

#include "gimage/scene.h"
#include "remesh/remesh.h"

namespace gim::exporter {

// PNG bytes of `image`, encoded in memory by OpenImageIO; PNG row 0 is image row 0. The same
// image gives the same bytes (no time or text chunks). Throws gim::Error(InvalidArgument) for an
// inconsistent image, (Io) when encoding fails; messages start with `what`.
std::string encodePng(const Rgba8Image& image, const std::string& what);

// Throws gim::Error(InvalidArgument) "<what>: <problem>" unless scene.structureProblem() is "".
void checkStructure(const Scene& scene, const std::string& what);

// remesh(scene.charts[c].image), with messages "<what>: chart c: ...": InvalidArgument for a
// bad image, no triangles or non-finite positions / normals.
RemeshResult remeshChart(const Scene& scene, uint32_t c, const std::string& what);

}  // namespace gim::exporter
