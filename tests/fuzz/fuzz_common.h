#pragma once
// Shared by the libFuzzer harnesses: one private temporary folder per process, and a helper that
// writes the input there under a fixed name so the path-based readers can be called on it.
// Every reader must either return or throw gim::Error; anything else (a crash, a sanitizer
// report, another exception type, a hang, an allocation over the -malloc_limit_mb) is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "core/error.h"

namespace gim::fuzz {

// The folder, created on first use under temp_directory_path() (TMPDIR), removed at exit. A
// libFuzzer process ends with _Exit, which runs no atexit handler: run.sh points TMPDIR into the
// build folder and removes it after each harness.
inline const std::filesystem::path& tempFolder() {
  static const std::filesystem::path dir = [] {
    std::string pattern = (std::filesystem::temp_directory_path() / "gim_fuzz_XXXXXX").string();
    if (!::mkdtemp(pattern.data())) std::abort();
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(tempFolder(), ec);
    });
    return std::filesystem::path(pattern);
  }();
  return dir;
}

// Writes `size` bytes to `name` in the folder (replacing it) and returns the path.
inline std::string writeInput(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = (tempFolder() / name).string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  if (std::fclose(f) != 0) std::abort();
  return path;
}

// Runs `f`; gim::Error is the expected way to refuse an input, so it is swallowed.
template <class F>
void expectOnlyGimErrors(F&& f) {
  try {
    f();
  } catch (const gim::Error&) {
  }
}

}  // namespace gim::fuzz
