#pragma once
// Helpers the gim subcommands share: output checks, number formatting, a small JSON writer.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/printable.h"

namespace gim::cli {

inline bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Fails before any work when the output's folder does not exist.
inline void checkOutputFolder(const std::string& output) {
  const std::filesystem::path parent = std::filesystem::path(output).parent_path();
  std::error_code ec;
  if (!parent.empty() && !std::filesystem::is_directory(parent, ec))
    throw Error(ErrorKind::Io, output + ": cannot write: folder " + parent.string() + " does not exist");
}

inline bool isGeometryImage(const std::string& path) { return endsWith(path, ".exr") || endsWith(path, ".EXR"); }

inline std::string fixed(double v, int digits) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

inline std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\', out += c;
    else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else out += c;
  }
  return out + "\"";
}

// Keeps insertion order; values are already JSON.
struct JsonObject {
  std::vector<std::pair<std::string, std::string>> fields;
  void add(const std::string& k, const std::string& jsonValue) { fields.emplace_back(k, jsonValue); }
  void num(const std::string& k, double v, int digits = 6) {
    add(k, std::isfinite(v) ? fixed(v, digits) : std::string("null"));
  }
  void count(const std::string& k, size_t v) { add(k, std::to_string(v)); }
  void str(const std::string& k, const std::string& v) { add(k, jsonString(v)); }
  std::string text() const {
    std::string s = "{";
    for (size_t i = 0; i < fields.size(); ++i)
      s += (i ? ", " : "") + jsonString(fields[i].first) + ": " + fields[i].second;
    return s + "}";
  }
};


int runBake(int argc, char** argv);

}  // namespace gim::cli
