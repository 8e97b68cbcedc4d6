#pragma once
// EXT_meshopt_compression (gltfpack -c / -cc, internal to the io module): buffer views stored in
// meshoptimizer's vertex and index codecs, with optional octahedral, quaternion or exponential
// filters. decodeMeshopt rewrites such a file, before tinygltf reads it, as a GLB whose one
// buffer holds every buffer view (the compressed ones decoded), without the extension: the glTF
// reader then sees a plain file. Fallback buffers (no data, only a size) are dropped.
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace gim::io {

// An external buffer's bytes by its uri, read (and confined) by the caller; throws gim::Error.
using ReadExternal = std::function<std::vector<unsigned char>(const std::string& uri)>;

// nullopt when the file does not use EXT_meshopt_compression (or is not JSON at all: the glTF
// reader then reports it); else the rewritten GLB. Throws gim::Error(Parse) "<source>:
// bufferView 3: EXT_meshopt_compression: ..." for data that does not decode or views that do not
// fit their buffers, Error(Resource) for more than kMaxDecodedBytes of decoded views.
std::optional<std::string> decodeMeshopt(const std::string& source, const std::string& bytes, bool binary,
                                         const ReadExternal& readExternal);

inline constexpr size_t kMaxDecodedBytes = size_t(2) << 30;

}  // namespace gim::io
