// Buffers of the triangle-stream compute passes. The stream is the index buffer of the indexed
// draw: 3 vertex ids per kept triangle, id = deviceId(pixel, octant) of gim_bindings.glsl
// (renderer.cpp converts to gim_conventions.h's ids on read-back), in quad order
// (row-major over quads, t0 then t1), degenerate triangles left out: the order of the CPU
// remesher. The octant is the first one of its pixel holding a bit-identical normal, so corners
// that share a vertex in remesh() share an id here, and post-transform vertex reuse sees the
// same vertices as for remesh()'s mesh (read back, the id is remesh()'s vertexOctantId).
layout(std430, set = GIM_SET_CHART, binding = GIM_BINDING_QUAD_INFO) buffer QuadInfo { uint quadInfo[]; };    // (offset in row << 2) | keep mask
layout(std430, set = GIM_SET_CHART, binding = GIM_BINDING_ROW_INFO) buffer RowInfo { uint rowInfo[]; };      // row count, then row offset
layout(std430, set = GIM_SET_CHART, binding = GIM_BINDING_STREAM) buffer Stream { uint stream[]; };
layout(std430, set = GIM_SET_CHART, binding = GIM_BINDING_INDIRECT) buffer Indirect {
  uint indexCount; uint instanceCount; uint firstIndex; int vertexOffset; uint firstInstance;
} draw;                                                                        // VkDrawIndexedIndirectCommand
layout(std430, set = GIM_SET_CHART, binding = GIM_BINDING_FIRST_OCTANT) buffer FirstOctant { uint firstOctant[]; };  // per pixel: octant k -> bits 3k..3k+2
