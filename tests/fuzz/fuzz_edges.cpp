// libFuzzer harness for the --sharp-edges file reader (readEdgeList).
#include <string>

#include "features/features.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = gim::fuzz::writeInput("edges.txt", data, size);
  gim::fuzz::expectOnlyGimErrors([&] { gim::readEdgeList(path); });
  return 0;
}
