#pragma once
// All of gim (CMake target gim::gim; pkg-config gim): the baker (gim_bake.h), the renderer and
// the data types (gim_render.h), reconstruction quality (eval, sceneeval) and glTF export.
// Installed under <prefix>/include/gim; both <prefix>/include and <prefix>/include/gim are on
// the include path, so `#include <gim/gim.h>` works and the headers keep their own
// "module/module.h" includes. Everything is in namespace gim (the renderer in gim::vk).
#include "gim_bake.h"
#include "gim_render.h"

#include "eval/eval.h"
#include "export/export.h"
#include "sceneeval/sceneeval.h"
