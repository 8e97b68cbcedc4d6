#pragma once
// gim's renderer and the data it draws (CMake target gim::render; pkg-config gim): the geometry
// image and scene types (GeometryImage, RenderMesh, Scene), the CPU reconstruction (remesh), the
// headless Vulkan renderer with PNG helpers (gim::vk::Renderer, compareImages, readPng,
// writePng, checkGolden for render tests) and gim::Error. Needs GLM and Vulkan headers only.
#include <gim/gim_config.h>

#include "core/error.h"
#include "gim_conventions.h"
#include "gimage/gimage.h"
#include "gimage/scene.h"
#include "remesh/remesh.h"
#if GIM_HAVE_VULKAN
#include "vk/golden.h"
#include "vk/renderer.h"
#endif
