#pragma once
// One exception type for every user-facing failure. The message is a single line that names the
// problem and where it is ("bunny.obj: face 12: degenerate (zero-area) face"), so the command-line
// program can print what() and exit non-zero.
#include <new>
#include <stdexcept>
#include <string>

namespace gim {

enum class ErrorKind {
  Io,            // unreadable, truncated or unwritable file
  Parse,         // malformed file contents
  Format,        // damaged or foreign geometry-image file
  EmptyMesh,
  IndexOutOfRange,
  NonFinite,     // NaN or Inf coordinate
  DegenerateFace,
  NonManifoldEdge,
  NonManifoldVertex,
  InconsistentOrientation,
  Topology,      // wrong topology for the requested stage (not a disk, several components, ...)
  InvalidArgument,
  Solver,        // a numerical solver failed
  Resource,      // a request too large for memory
  Vulkan,
};

class Error : public std::runtime_error {
public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const { return kind_; }

private:
  ErrorKind kind_;
};

// Runs `work`; a std::bad_alloc inside it becomes Error(Resource, where + "out of memory " + doing),
// so that a request too large for this machine names the file and what was being read
// ("scene.gltf: mesh 2 primitive 0: out of memory reading its accessors").
template <class Work>
decltype(auto) namingOutOfMemory(const std::string& where, const std::string& doing, Work&& work) {
  try {
    return work();
  } catch (const std::bad_alloc&) {
    throw Error(ErrorKind::Resource, where + "out of memory " + doing);
  }
}

}  // namespace gim
