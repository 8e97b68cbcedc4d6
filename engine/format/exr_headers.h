#pragma once
// The OpenEXR headers of a file, parsed straight from its bytes before OpenImageIO opens it
// (internal to the format module): the size every part claims, so that the reader refuses a
// damaged or hostile header before anything (OpenEXR's tables included) is sized by it.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace gim::format {

struct ExrPartHeader {
  int64_t width = 0, height = 0;  // from dataWindow; 0 when it is missing
  uint64_t pixelBytes = 0;        // sum of the channels' sample sizes (chlist)
  bool hasVersion = false;        // a gim:version attribute of any type
  int version = 0;                // gim:version, 0 when absent or not an int
  int chart = -1;                 // gim:chart, -1 when absent or not an int
  int level = -1;                 // gim:level (LOD level parts), -1 when absent or not an int
  std::string content;            // gim:content, "" when absent
  std::string type;               // the part's "type" attribute ("scanlineimage", "tiledimage", ...), "" when absent
  bool tiled = false;             // a "tiles" attribute: a tiled (or mipmapped) part
  std::optional<int32_t> chunkCount;  // the "chunkCount" attribute (multi-part files)
  // "" or the first thing in this header OpenEXR would read differently from this parser or size
  // by a count inside a value (a name too long for the version field, a type gim files do not
  // hold, a fixed-size type with another size, a channel list not ending at its size).
  std::string layoutProblem;
  int compression = -1;           // the "compression" attribute's value, -1 when absent
};

// The number of entries of the part's chunk offset table, which OpenEXR allocates on opening:
// chunkCount where the header gives it (a negative count is refused before), else one per block of scanlines (the block height of the
// compression). The table is stored in the file, 8 bytes an entry, so an honest count is at most
// the file's size / 8. Meaningful for scanline parts with a data window.
uint64_t offsetTableEntries(const ExrPartHeader& h);

// The headers of every part of `path` (one for a single-part file), in file order; throws
// Error(Format, "<path>: not a readable OpenEXR file: <why>") when the bytes are not OpenEXR
// headers (no magic number, a header running past the end of the file, ...).
std::vector<ExrPartHeader> readExrHeaders(const std::string& path, uint64_t fileBytes);

}  // namespace gim::format
