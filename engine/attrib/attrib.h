#pragma once
// Base-colour attribute images (Gu et al. 2002: the geometry image's own domain is the texture
// domain). Texel (i, j) of a chart's attribute image lies at grid-domain point (s, t) =
// (i, j) / (width - 1) in [0,1]^2 and holds the input's colour at the surface point that the
// reconstruction (engine/remesh, paper §3.3) puts there: the regular-grid quad containing (s, t),
// its triangle by the diagonal bit (gim_conventions.h kTriCorner), barycentric weights there
// applied to the three samples' deformed uv (GeometryImage::uv, times a rectangle's extent) give a parameter point, which
// the parameterization maps to a disk face and a 3D point, which lies on one input triangle,
// whose corner texcoords and colours give the colour. The reconstruction's TEXCOORD_0 is
// (x / (width - 1), y / (height - 1)) per sample, so a viewer sampling this image with it sees the input's colours.
#include <span>
#include <vector>

#include <glm/glm.hpp>

#include "gimage/gimage.h"
#include "gimage/scene.h"
#include "io/input_scene.h"
#include "mesh/mesh.h"

namespace gim {

// What a chart's input surface carries: the component's triangles (3D, the same space and
// geometry as the disk mesh) with per-corner TEXCOORD_0 and COLOR_0 (either may be empty), and
// the material's base-colour texture (may be null) with its KHR_texture_transform.
struct ColorSource {
  std::span<const Vec3> points;
  std::span<const Triangle> triangles;
  std::span<const glm::vec2> cornerTexcoords;  // 3 per triangle (triangle t: 3t .. 3t+2), or empty
  std::span<const glm::vec4> cornerColors;     // 3 per triangle, or empty (linear RGBA)
  const InputTexture* texture = nullptr;       // decoded RGBA8 (sRGB colour, linear alpha), wrap modes, mag filter
  TextureRef ref;                              // only ref's transform is read (the texture is `texture`)
};

// The attribute image of one chart, (scale * (width - 1) + 1) x (scale * (height - 1) + 1) texels
// for a width x height geometry image, rows from t = 0
// (gimage/scene.h Rgba8Image). `disk` and `diskUv` are the parameterization the chart was
// sampled from (Parameterization::mesh / ::uv); scale = texels per grid spacing (>= 1).
// Colour = texture(ref.transform(texcoord)) * COLOR_0, without the material's factor:
//  - the input triangle of a texel: the one its 3D point lies on (within 1e-6 of the source's
//    bounding-box diagonal) whose normal agrees best with the disk face it falls in (so a texel
//    next to a crease takes the face it falls in, never the other side); none within reach:
//    the nearest. The disk face's centroid is looked up once; when its three corners lie on
//    that triangle (the disk is the input cut open and split: the usual case), every texel of
//    the face takes it;
//  - texcoords and colours: that triangle's corner values at the barycentric weights of the 3D
//    point's closest point on it; a texture without texcoords is read at transform((0, 0));
//  - the texture: glTF conventions (uv (0,0) = first row, texel centres at (i + 0.5) / size),
//    wrapS / wrapT repeat, clamp-to-edge or mirrored repeat (any other value: repeat); bilinear
//    filtering of the sRGB-decoded (linear) texels, or nearest when magFilter is NEAREST;
//  - combining: linear texture colour times linear COLOR_0 (each channel clamped to [0, 1]),
//    stored as sRGB bytes (linearToSrgb); alpha is linear (texture alpha / 255 times COLOR_0's
//    alpha, byte = round(255 a)). Without vertex colours a NEAREST texel's bytes come back
//    unchanged; without a texture the colour is COLOR_0 alone.
// Returns an empty image when the source has neither a texture nor corner colours.
// Cost: one BVH query per disk face, then per texel a point location in the parameter domain
// (starting from the previous texel's face) and a texture read; rows are spread over `threads`
// worker threads (0: the machine's cores), and the result does not depend on their number.
// Throws gim::Error: image arrays not n x n (sizeProblem) or a uv array missing, scale < 1,
// diskUv not one per disk vertex, corner arrays neither empty nor 3 per triangle, no source
// triangles, a texture whose bytes do not match its size (InvalidArgument); a triangle corner
// out of range (IndexOutOfRange); a non-finite sample uv, point, texcoord or colour (NonFinite);
// an image wider than 32768 texels (Resource).
Rgba8Image sampleBaseColor(const GeometryImage& image, const SurfaceMesh& disk, const std::vector<Vec2>& diskUv,
                           const ColorSource& source, int scale, int threads = 0);

// sRGB transfer function (IEC 61966-2-1): byte -> linear value in [0, 1], and linear value ->
// the nearest byte in the encoded space (round(255 * encode(v)), v clamped to [0, 1]; NaN -> 0).
// linearToSrgb(srgbToLinear(b)) == b for every byte.
double srgbToLinear(uint8_t byte);
uint8_t linearToSrgb(double linear);

// TextureRef::transform (io/input_scene.h) is defined in engine/attrib/texture.cpp:
// uv' = offset + R * (scale * uv), R = [cos r, sin r; -sin r, cos r] (rows), counter-clockwise in
// glTF's v-down uv space: the spec's worked example and KhronosGroup/glTF issue #1563 (the
// extension's GLSL listing has the transpose). The same in double precision:
Vec2 transformTexcoord(const TextureRef& ref, Vec2 uv);

// The texture's linear RGBA at texture coordinate uv (after any transform), as described above
// (wrap modes, bilinear or nearest, sRGB decoded colour, alpha / 255). Non-finite uv reads as 0.
// The texture must hold width * height * 4 bytes (sampleBaseColor checks it).
glm::dvec4 sampleTexture(const InputTexture& texture, Vec2 uv);

}  // namespace gim
