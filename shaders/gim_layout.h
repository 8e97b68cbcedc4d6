// The interface between engine/vk/renderer.cpp and shaders/: descriptor sets and bindings,
// shading modes, draw flags and workgroup sizes. Included by C++ and GLSL (plain #defines, so
// the values also serve in GLSL layout qualifiers); the push constant block is in
// gim_bindings.glsl, mirrored by renderer.cpp's Push (static_assert on its size and offsets).
#ifndef GIM_LAYOUT_H
#define GIM_LAYOUT_H

// Set 0, one per renderer: the frame (camera and light), uniform buffer.
#define GIM_SET_FRAME 0
#define GIM_BINDING_FRAME 0
// Set 1, one per chart: the geometry image and the triangle stream built from it.
#define GIM_SET_CHART 1
// The two sample layouts of gim_bindings.glsl (engine/vk/uploads.h ChartLayout):
#define GIM_BINDING_POSITION 0      // usampler2D: float32 bits (RGBA32_UINT) or 16-bit words (RG32_UINT)
#define GIM_BINDING_NORMAL 1        // sampler2DArray, RGBA32F, layer = octant (float32 layout; else 1x1)
#define GIM_BINDING_FLAGS 2         // usampler2D: R32_UINT kFlag* bits, or RG32_UINT (sample word, normal base)
#define GIM_BINDING_QUAD_INFO 3     // storage buffers of stream.glsl
#define GIM_BINDING_ROW_INFO 4
#define GIM_BINDING_STREAM 5
#define GIM_BINDING_INDIRECT 6
#define GIM_BINDING_FIRST_OCTANT 7
#define GIM_BINDING_CHART_TABLE 8   // readonly: the layout, the position box, the normal table
#define GIM_CHART_IMAGES 3          // bindings 0..2 are images, 3..8 storage buffers
#define GIM_CHART_BINDINGS 9
// ChartTable.info bits.
#define GIM_TABLE_QUANTIZED 1u      // positions: 16-bit words in the box (else float32 bits)
#define GIM_TABLE_COMPACT 2u        // normals: sample word + base into normalCodes (else the array image)
// Set 2, one per chart or mesh: the base colour image (RGBA8 UNORM, linear, clamp to edge).
#define GIM_SET_COLOR 2
#define GIM_BINDING_BASE_COLOR 0
// Set 3, one per LOD draw (a chart with a LodChain drawn with RenderOptions::lod): the buffers
// of shaders/lod.glsl, all storage buffers. 1..3 belong to the chart, the rest to the draw.
#define GIM_SET_LOD 3
#define GIM_LOD_BINDING_PARAMS 0     // LodParams: camera and policy of this draw and frame
#define GIM_LOD_BINDING_BOUNDS 1     // per level and tile (LodChain::bounds order): 2 vec4
#define GIM_LOD_BINDING_CORNER_GROUP 2
#define GIM_LOD_BINDING_EDGE_GROUP 3
#define GIM_LOD_BINDING_TILE_LEVEL 4
#define GIM_LOD_BINDING_BORDER_LEVEL 5
#define GIM_LOD_BINDING_QUAD_INFO 6
#define GIM_LOD_BINDING_ROW_INFO 7
#define GIM_LOD_BINDING_STREAM 8
#define GIM_LOD_BINDING_INDIRECT 9
#define GIM_LOD_BINDINGS 10

// Push constant `mode`.
#define GIM_MODE_LIT 0u
#define GIM_MODE_NORMALS 1u
#define GIM_MODE_FLAT 2u
#define GIM_MODE_WIRE 3u
// Push constant `flags`.
#define GIM_DRAW_TEXTURED 1u        // multiply the base colour by the base colour image
#define GIM_DRAW_LEVELS_SHIFT 8u    // bits 8..15: levels of the chart's atlas (1 without a chain)

// Workgroup sizes of the stream passes: per pixel / quad (square groups), per quad row.
#define GIM_GROUP_2D 8
#define GIM_GROUP_ROWS 64
// LOD passes: per tile (select, border levels), per quad row of a tile.
#define GIM_GROUP_TILES 64

#endif
