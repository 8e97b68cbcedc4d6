// doctest's main, with one change: listing the test cases (what ctest's discovery runs) includes
// the ones a doctest::skip holds. Run alone, such a case runs nothing, and ctest reports it as
// skipped (SKIP_REGULAR_EXPRESSION in tests/CMakeLists.txt) instead of leaving it out.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <cstring>

int main(int argc, char** argv) {
  doctest::Context context;
  context.applyCommandLine(argc, argv);
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--list-test-cases") == 0 || std::strcmp(argv[i], "-ltc") == 0)
      context.setOption("no-skip", true);
  return context.run();
}
