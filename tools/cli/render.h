#pragma once
// `gim render IN -o OUT.png ...`: headless Vulkan rendering of a geometry image or a mesh.
// Returns the exit status; throws gim::Error for the caller to print as one line.
int runRender(int argc, char** argv);
