#pragma once
// The binary glTF 2.0 container (.glb): 12-byte header, JSON chunk (padded with spaces), BIN
// chunk (padded with zeros, omitted when empty), each chunk 4-byte aligned. Shared by the
// single-mesh writer (writeMesh) and the scene exporter (engine/export).
#include <string>

namespace gim {

// `json` is the glTF JSON text, `bin` the bytes of buffer 0 (its byteLength in the JSON must be
// bin.size() before padding).
std::string glbContainer(std::string json, std::string bin);

}  // namespace gim
