#pragma once
// gim_bench's scene table: per input scene one markdown row of structure (nodes, instances,
// meshes, charts, samples), time per stage, peak memory and world-space fidelity of gim's .glb
// next to gltfpack's simplifier (-si R) at about the same stored vertex count.
#include <string>
#include <vector>

namespace gim::bench {

struct SceneTableOptions {
  std::vector<size_t> budgets = {1024, 4096, 16384, 262144};  // SceneBakeOptions::budget, one row each
  size_t samples = 50000;                        // geometry and colour evaluation samples
  std::string gltfDir;                           // Khronos samples: DIR/Name/Name.gltf|.glb
  std::vector<std::string> files;                // more inputs (any readScene format)
};

// Prints the table to stdout. Each row's measurement runs in a child process (its peak memory is
// its own); a scene that fails prints its error in its row. gltfpack is run as
// `node $GIM_NPM_CACHE/node_modules/gltfpack/cli.js` (default cache ~/.cache/gim-npm,
// tools/install-gltfpack.sh); without it the peer columns say so. Returns 0.
int printSceneTable(const SceneTableOptions& options);

}  // namespace gim::bench
