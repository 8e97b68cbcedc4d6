// Buffers of the triangle-stream compute passes. The stream holds 3 vertex ids per kept
// triangle, id = (pixel << kOctantBits) | octant, in quad order (row-major over quads, t0 then
// t1), degenerate triangles left out: the order of the CPU remesher.
layout(std430, set = 0, binding = 3) buffer QuadInfo { uint quadInfo[]; };    // (offset in row << 2) | keep mask
layout(std430, set = 0, binding = 4) buffer RowInfo { uint rowInfo[]; };      // row count, then row offset
layout(std430, set = 0, binding = 5) buffer Stream { uint stream[]; };
layout(std430, set = 0, binding = 6) buffer Indirect { uint vertexCount; uint instanceCount; uint firstVertex; uint firstInstance; } draw;
