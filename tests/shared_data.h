#pragma once
// ../shared/data beside the source tree, or GIM_DATA_DIR when set. A user's clone lacks it: the
// tests that read it skip (doctest::skip) when the file they need is not there.
#include <cstdlib>
#include <filesystem>

inline std::filesystem::path sharedData() {
  const char* env = std::getenv("GIM_DATA_DIR");
  return env && *env ? std::filesystem::path(env) : std::filesystem::path(GIM_SOURCE_DIR) / ".." / "shared" / "data";
}
inline std::filesystem::path sharedModels() { return sharedData() / "models"; }
