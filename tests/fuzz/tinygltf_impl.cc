// tinygltf compiled into the scene fuzzer with the sanitizers and the coverage hooks:
// these definitions take the place of Debian's libtinygltf.so (not instrumented), so
// libFuzzer steers by tinygltf's branches and ASan checks its memory accesses. stb_image
// (the image decoder under it) stays Debian's libstb, not instrumented.
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
