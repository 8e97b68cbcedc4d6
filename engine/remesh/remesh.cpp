#include "remesh/remesh.h"

#include <bit>
#include <string>

#include "core/error.h"
#include "gim_conventions.h"

namespace gim {

namespace {

bool sameBits(const glm::vec3& a, const glm::vec3& b) {
  return std::bit_cast<uint32_t>(a.x) == std::bit_cast<uint32_t>(b.x) &&
         std::bit_cast<uint32_t>(a.y) == std::bit_cast<uint32_t>(b.y) &&
         std::bit_cast<uint32_t>(a.z) == std::bit_cast<uint32_t>(b.z);
}

void checkImage(const GeometryImage& image) {
  const auto fail = [](const std::string& what) { throw Error(ErrorKind::InvalidArgument, "remesh: " + what); };
  if (const std::string problem = sizeProblem(image); !problem.empty()) fail(problem);
  if (image.pixels() > (size_t(1) << (32 - conv::kOctantBits)))
    fail("image of " + std::to_string(image.width) + " x " + std::to_string(image.height) + " pixels is too large");
}

}  // namespace

RemeshResult remesh(const GeometryImage& image) {
  checkImage(image);
  const size_t w = size_t(image.width), h = size_t(image.height);
  const size_t np = image.pixels();
  RemeshResult r;
  std::vector<uint32_t> vertexOf(np * conv::kOctants);
  for (size_t p = 0; p < np; ++p) {
    for (uint32_t k = 0; k < conv::kOctants; ++k) {
      const glm::vec3& nk = image.normal[p * conv::kOctants + k];
      uint32_t v = kInvalid;
      for (uint32_t j = 0; j < k && v == kInvalid; ++j)
        if (sameBits(image.normal[p * conv::kOctants + j], nk)) v = vertexOf[p * conv::kOctants + j];
      if (v == kInvalid) {
        v = uint32_t(r.mesh.positions.size());
        r.mesh.positions.push_back(image.position[p]);
        r.mesh.normals.push_back(nk);
        r.vertexOctantId.push_back(uint32_t(p << conv::kOctantBits) | k);
      }
      vertexOf[p * conv::kOctants + k] = v;
    }
  }

  r.mesh.indices.reserve((w - 1) * (h - 1) * 6);
  for (size_t y = 0; y + 1 < h; ++y) {
    for (size_t x = 0; x + 1 < w; ++x) {
      const uint32_t d = (image.flags[y * w + x] & conv::kFlagDiagonalBD) ? 1u : 0u;
      for (uint32_t t = 0; t < 2; ++t) {
        size_t pix[3];
        uint32_t vid[3];
        for (uint32_t i = 0; i < 3; ++i) {
          const uint32_t entry = d * 6 + t * 3 + i;
          const uint32_t corner = conv::kTriCorner[entry];
          pix[i] = (y + size_t(conv::kCornerDy[corner])) * w + x + size_t(conv::kCornerDx[corner]);
          vid[i] = vertexOf[pix[i] * conv::kOctants + conv::kTriOctant[entry]];
        }
        const glm::vec3 &p0 = image.position[pix[0]], &p1 = image.position[pix[1]], &p2 = image.position[pix[2]];
        if (sameBits(p0, p1) || sameBits(p1, p2) || sameBits(p0, p2)) {
          ++r.droppedTriangles;
          continue;
        }
        r.mesh.indices.insert(r.mesh.indices.end(), {vid[0], vid[1], vid[2]});
      }
    }
  }
  return r;
}

}  // namespace gim
