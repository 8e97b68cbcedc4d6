#pragma once
// The binary glTF 2.0 container (.glb): 12-byte header, JSON chunk (padded with spaces), BIN
// chunk (padded with zeros, omitted when empty), each chunk 4-byte aligned. Shared by the
// single-mesh writer (writeMesh) and the scene exporter (engine/export).
#include <cstddef>
#include <cstdint>
#include <string>

namespace gim {

// `json` is the glTF JSON text, `bin` the bytes of buffer 0 (its byteLength in the JSON must be
// bin.size() before padding).
std::string glbContainer(std::string json, std::string bin);

// The little-endian 32-bit word at byte `at` of a GLB (the caller checks that 4 bytes are there).
inline uint32_t glbWord(const std::string& bytes, size_t at) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data()) + at;
  return uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
}

}  // namespace gim
