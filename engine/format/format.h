#pragma once
// The .gim.exr file (docs/format.md). Version 2 holds a whole Scene as a multi-part OpenEXR
// (through OpenImageIO, readable by `oiiotool --info -v -a`): one part per chart's geometry
// image, one per chart's base-colour image, one per coarser level of a chart's LOD chain plus
// one of its tile bounds (Chart::lod), and the scene graph (meshes, nodes, materials) as JSON
// in part 0's gim:scene attribute. Version 1 (one geometry image) is still read.
// Writes are atomic (temporary + rename) and deterministic (same scene, same bytes); readers
// check every header before allocating and throw gim::Error(Format) with a one-line message that
// names the file and the part ("scene.gim.exr: part 3 (chart 2): missing channel N3.Y").
#include <string>

#include "gimage/gimage.h"
#include "gimage/scene.h"

namespace gim {

// The version writeSceneFile writes; readers accept 1, 2 and 3.
inline constexpr int kFormatVersion = 2;
// The version of a file written with WriteOptions::compact: version 2 whose geometry and LOD
// level parts are compact (docs/format.md), so that a build without them refuses it by version.
inline constexpr int kCompactFormatVersion = 3;

struct WriteOptions {
  // Compact geometry and LOD level parts: each sample's distinct normals only, octahedral 2 x 16
  // bits, positions 16 bits per axis in the chart's box where that errs less than 1e-5 of its
  // diagonal (else float32). The reader decodes them into the same GeometryImage arrays.
  bool compact = false;
};

// Writes `scene` (at least one chart). Throws Error(InvalidArgument) for a scene the reader would
// refuse (no chart, Scene::structureProblem(), an invalid geometry or base-colour image, a LOD
// chain lodProblem() refuses or with an invalid level, a non-finite material or transform value,
// a name that is not UTF-8, up axis not 1 or 2) before touching `path`, Error(Io) when the file cannot be written (no partial file is left).
// With options.compact, the compact parts and version kCompactFormatVersion; the default writes
// today's bit-exact layout, byte for byte.
void writeSceneFile(const std::string& path, const Scene& scene, const WriteOptions& options = {});

// Reads a version-2 or -3 file, or a version-1 file as singleMeshScene({image}, image.source).
// Error(Io): missing, a folder, unreadable. Error(Format): foreign or damaged. Error(Resource):
// the file's pixels need more than half the memory available now.
Scene readSceneFile(const std::string& path);

// One geometry image: writes the version-2 file of singleMeshScene({image}, image.source).
void writeGeometryImage(const std::string& path, const GeometryImage& image);

// The image of a file holding exactly one chart (version 1 or 2); a file of several charts is
// Error(Format) "<path>: holds N charts; use readSceneFile" (found from the headers, before any
// pixel is read).
GeometryImage readGeometryImage(const std::string& path);

// The gim:version of a file (1, 2 or 3) from its first header, with readSceneFile's errors for
// files that are not geometry images or of a version this build does not read.
int readFormatVersion(const std::string& path);

}  // namespace gim
