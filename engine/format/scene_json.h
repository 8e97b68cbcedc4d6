#pragma once
// The scene graph of a version-2 .gim.exr file: the JSON text of part 0's gim:scene attribute
// (internal to the format module; schema in docs/format.md). It holds the source name, up axis,
// materials, meshes (name, charts), nodes and roots; the charts themselves are the file's parts.
#include <string>

#include "gimage/scene.h"

namespace gim::format {

// One line of JSON, keys in a fixed order, numbers in the shortest form that reads back to the
// same bits: equal scenes give equal text. Throws Error(InvalidArgument, where + problem) for
// what JSON cannot hold (a non-finite number, a name that is not UTF-8) or the reader refuses
// (up axis other than 1 or 2).
std::string sceneToJson(const Scene& scene, const std::string& where);

// Fills scene.source, upAxis, materials, meshes, nodes and roots from `text`, checking every
// key, type and index (`charts` is how many charts the file holds); throws Error(Format,
// where + "gim:scene: " + "nodes[2].mesh: ..."). The caller checks the finished scene with
// Scene::structureProblem().
void sceneFromJson(const std::string& text, size_t charts, Scene& scene, const std::string& where);

}  // namespace gim::format
