#include "io/gltf_meshopt.h"

#include <cstdint>
#include <cstring>

#include <meshoptimizer.h>
#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "core/error.h"
#include "io/glb.h"

namespace gim::io {

namespace {

using Json = nlohmann::json;
constexpr const char* kExtension = "EXT_meshopt_compression";

// The JSON and BIN chunks of a GLB; false when the container is malformed (the reader says so).
bool splitGlb(const std::string& bytes, std::string& json, std::string& bin) {
  if (bytes.size() < 20 || bytes.compare(0, 4, "glTF") != 0) return false;
  const size_t jsonLength = glbWord(bytes, 12);
  if (glbWord(bytes, 16) != 0x4E4F534Au || jsonLength > bytes.size() - 20) return false;
  json = bytes.substr(20, jsonLength);
  const size_t at = 20 + jsonLength;
  if (bytes.size() - at >= 8 && glbWord(bytes, at + 4) == 0x004E4942u) {
    const size_t binLength = glbWord(bytes, at);
    if (binLength > bytes.size() - at - 8) return false;
    bin = bytes.substr(at + 8, binLength);
  }
  return true;
}

void dropExtension(Json& j, const char* list) {
  if (!j.contains(list) || !j[list].is_array()) return;
  Json kept = Json::array();
  for (const Json& e : j[list])
    if (!(e.is_string() && e.get<std::string>() == kExtension)) kept.push_back(e);
  if (kept.empty()) j.erase(list);
  else j[list] = kept;
}

class Decoder {
public:
  Decoder(const std::string& source, const ReadExternal& readExternal) : source_(source), readExternal_(readExternal) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw Error(ErrorKind::Parse, source_ + ": " + where + ": " + what);
  }

  // An unsigned integer member of `o`, `fallback` when absent.
  uint64_t count(const Json& o, const char* key, const std::string& where, std::optional<uint64_t> fallback = {}) const {
    if (!o.contains(key)) {
      if (!fallback) fail(where, std::string("missing ") + key);
      return *fallback;
    }
    const Json& v = o[key];
    if (!v.is_number_unsigned()) fail(where, std::string(key) + " is not a non-negative integer");
    return v.get<uint64_t>();
  }

  std::string run(Json& j, const std::string& glbBin, bool binary) {
    // Every buffer's bytes (a fallback buffer has none), laid end to end in one new buffer.
    Json& buffers = j["buffers"];
    if (!buffers.is_array()) fail("buffers", "not an array");
    std::vector<size_t> base(buffers.size(), 0);
    std::vector<std::vector<unsigned char>> data(buffers.size());
    std::vector<uint8_t> fallback(buffers.size(), 0);
    for (size_t i = 0; i < buffers.size(); ++i) {
      const Json& b = buffers[i];
      const std::string where = "buffer " + std::to_string(i);
      if (!b.is_object()) fail(where, "not an object");
      const uint64_t length = count(b, "byteLength", where);
      // A fallback buffer stands in for the decoded data of old readers: no bytes unless it names some.
      if (!b.contains("uri") && b.contains("extensions") && b["extensions"].contains(kExtension) &&
          b["extensions"][kExtension].value("fallback", false)) {
        fallback[i] = 1;
        continue;
      }
      if (!b.contains("uri")) {
        if (!binary || i != 0) fail(where, "no uri (only buffer 0 of a .glb is the binary chunk)");
        data[i].assign(glbBin.begin(), glbBin.end());
      } else {
        if (!b["uri"].is_string()) fail(where, "uri is not a string");
        const std::string uri = b["uri"].get<std::string>();
        if (tinygltf::IsDataURI(uri)) {
          std::string mime;
          if (!tinygltf::DecodeDataURI(&data[i], mime, uri, size_t(length), false))
            fail(where, "data URI is not base64-encoded");
        } else {
          data[i] = readExternal_(uri);
        }
      }
      if (data[i].size() < length)
        fail(where, "has " + std::to_string(data[i].size()) + " bytes, less than its byteLength " + std::to_string(length));
      base[i] = append(data[i].data(), size_t(length));
    }

    Json& views = j["bufferViews"];
    if (!views.is_array()) fail("bufferViews", "not an array");
    for (size_t k = 0; k < views.size(); ++k) {
      Json& v = views[k];
      const std::string where = "bufferView " + std::to_string(k);
      if (!v.is_object()) fail(where, "not an object");
      const bool compressed = v.contains("extensions") && v["extensions"].is_object() && v["extensions"].contains(kExtension);
      if (!compressed) {
        const uint64_t b = count(v, "buffer", where);
        if (b >= buffers.size()) fail(where, "buffer " + std::to_string(b) + " does not exist");
        if (fallback[b]) fail(where, "reads buffer " + std::to_string(b) + ", a fallback buffer without data");
        v["buffer"] = 0;
        v["byteOffset"] = count(v, "byteOffset", where, 0) + base[b];
        continue;
      }
      const size_t offset = decodeView(v["extensions"][kExtension], where + ": " + kExtension, buffers.size(), data, fallback);
      v["extensions"].erase(kExtension);
      if (v["extensions"].empty()) v.erase("extensions");
      v["buffer"] = 0;
      v["byteOffset"] = offset;
      v["byteLength"] = out_.size() - offset;
    }
    buffers = Json::array({Json{{"byteLength", out_.size()}}});
    dropExtension(j, "extensionsUsed");
    dropExtension(j, "extensionsRequired");
    return glbContainer(j.dump(), std::move(out_));
  }

private:
  // Appends `n` bytes 4-byte aligned; returns where they start.
  size_t append(const unsigned char* bytes, size_t n) {
    out_.resize((out_.size() + 3) & ~size_t(3), '\0');
    const size_t at = out_.size();
    if (n > kMaxDecodedBytes - std::min(at, kMaxDecodedBytes))
      throw Error(ErrorKind::Resource, source_ + ": the buffers need more than " +
                                           std::to_string(kMaxDecodedBytes >> 30) + " GiB once decoded");
    out_.append(reinterpret_cast<const char*>(bytes), n);
    return at;
  }

  size_t decodeView(const Json& e, const std::string& where, size_t bufferCount,
                    const std::vector<std::vector<unsigned char>>& data, const std::vector<uint8_t>& fallback) {
    if (!e.is_object()) fail(where, "not an object");
    const uint64_t b = count(e, "buffer", where), offset = count(e, "byteOffset", where, 0);
    const uint64_t length = count(e, "byteLength", where), stride = count(e, "byteStride", where);
    const uint64_t n = count(e, "count", where);
    const std::string mode = e.value("mode", std::string()), filter = e.value("filter", std::string("NONE"));
    if (b >= bufferCount || fallback[b]) fail(where, "buffer " + std::to_string(b) + " does not exist or has no data");
    if (offset > data[b].size() || length > data[b].size() - offset)
      fail(where, "bytes " + std::to_string(offset) + " + " + std::to_string(length) + " run past the end of buffer " +
                      std::to_string(b));
    if (stride == 0 || stride > 256) fail(where, "byteStride " + std::to_string(stride) + " is not 1..256");
    if (n > kMaxDecodedBytes / stride)
      throw Error(ErrorKind::Resource, source_ + ": " + where + ": " + std::to_string(n) + " elements of " +
                                           std::to_string(stride) + " bytes are more than " +
                                           std::to_string(kMaxDecodedBytes >> 30) + " GiB");
    std::vector<unsigned char> decoded(size_t(n * stride));
    const unsigned char* src = data[b].data() + offset;
    int rc = 0;
    if (mode == "ATTRIBUTES") {
      if (stride % 4 != 0) fail(where, "ATTRIBUTES with byteStride " + std::to_string(stride) + " (a multiple of 4)");
      rc = meshopt_decodeVertexBuffer(decoded.data(), size_t(n), size_t(stride), src, size_t(length));
    } else if (mode == "TRIANGLES" || mode == "INDICES") {
      if (stride != 2 && stride != 4) fail(where, mode + " with byteStride " + std::to_string(stride) + " (2 or 4)");
      if (mode == "TRIANGLES" && n % 3 != 0) fail(where, "TRIANGLES with a count of " + std::to_string(n) + " (a multiple of 3)");
      rc = mode == "TRIANGLES" ? meshopt_decodeIndexBuffer(decoded.data(), size_t(n), size_t(stride), src, size_t(length))
                               : meshopt_decodeIndexSequence(decoded.data(), size_t(n), size_t(stride), src, size_t(length));
    } else {
      fail(where, "unknown mode \"" + mode + "\" (ATTRIBUTES, TRIANGLES or INDICES)");
    }
    if (rc != 0)
      fail(where, "the " + mode + " data does not decode (meshoptimizer " + std::to_string(MESHOPTIMIZER_VERSION / 1000) +
                      "." + std::to_string(MESHOPTIMIZER_VERSION % 1000 / 10) + " error " + std::to_string(rc) +
                      ": damaged, or a newer codec version)");
    if (filter != "NONE") {
      if (mode != "ATTRIBUTES") fail(where, "filter " + filter + " on " + mode + " data");
      if (filter == "OCTAHEDRAL") {
        if (stride != 4 && stride != 8) fail(where, "OCTAHEDRAL filter with byteStride " + std::to_string(stride) + " (4 or 8)");
        meshopt_decodeFilterOct(decoded.data(), size_t(n), size_t(stride));
      } else if (filter == "QUATERNION") {
        if (stride != 8) fail(where, "QUATERNION filter with byteStride " + std::to_string(stride) + " (8)");
        meshopt_decodeFilterQuat(decoded.data(), size_t(n), size_t(stride));
      } else if (filter == "EXPONENTIAL") {
        meshopt_decodeFilterExp(decoded.data(), size_t(n), size_t(stride));
      } else {
        fail(where, "unknown filter \"" + filter + "\" (NONE, OCTAHEDRAL, QUATERNION or EXPONENTIAL)");
      }
    }
    return append(decoded.data(), decoded.size());
  }

  const std::string& source_;
  const ReadExternal& readExternal_;
  std::string out_;
};

}  // namespace

std::optional<std::string> decodeMeshopt(const std::string& source, const std::string& bytes, bool binary,
                                         const ReadExternal& readExternal) {
  std::string json, bin;
  if (binary) {
    if (!splitGlb(bytes, json, bin)) return std::nullopt;
  } else {
    json = bytes;
  }
  if (json.find(kExtension) == std::string::npos) return std::nullopt;
  Json j = Json::parse(json, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return std::nullopt;
  bool used = false;
  for (const char* list : {"extensionsUsed", "extensionsRequired"})
    if (j.contains(list) && j[list].is_array())
      for (const Json& e : j[list]) used |= e.is_string() && e.get<std::string>() == kExtension;
  if (!used) return std::nullopt;
  try {
    return Decoder(source, readExternal).run(j, bin, binary);
  } catch (const Json::exception& e) {
    throw Error(ErrorKind::Parse, source + ": " + kExtension + ": " + e.what());
  }
}

}  // namespace gim::io
