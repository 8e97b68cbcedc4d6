// libFuzzer harness for the .gim.exr readers (engine/format): the input is written to a file in a
// private folder and read with readFormatVersion, readGeometryImage and readSceneFile.
#include <string>

#include "format/format.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using gim::fuzz::expectOnlyGimErrors;
  const std::string path = gim::fuzz::writeInput("input.gim.exr", data, size);
  expectOnlyGimErrors([&] { gim::readFormatVersion(path); });
  expectOnlyGimErrors([&] { gim::readGeometryImage(path); });
  expectOnlyGimErrors([&] { gim::readSceneFile(path); });
  return 0;
}
