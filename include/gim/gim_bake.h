#pragma once
// gim's baker (CMake target gim::bake): mesh and scene readers and writers (io), polygon-soup
// repair, the baking stages (features, parameterization, cut, seam, snapping, sampling) with
// bake() running them all, scene baking (bakeScene, base-colour attribute images), the
// .gim.exr format and meshes generated in code (scenes).
#include <gim/gim_config.h>

#include "attrib/attrib.h"
#include "bake/bake.h"
#include "core/error.h"
#include "cut/cut.h"
#include "features/features.h"
#include "format/format.h"
#include "gimage/gimage.h"
#include "gimage/scene.h"
#include "io/input_scene.h"
#include "io/io.h"
#include "mesh/mesh.h"
#include "param/param.h"
#include "repair/repair.h"
#include "sample/sample.h"
#include "scenebake/scenebake.h"
#include "scenes/scenes.h"
#include "scenes/solids.h"
#include "seam/seam.h"
#include "snap/snap.h"
