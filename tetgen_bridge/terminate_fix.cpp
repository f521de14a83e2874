// Replaces TetGen 1.5.0's terminatetetgen(). Debian's libtet calls it through the PLT on every
// error; the inline original frees the mesh and then throws, after which ~tetgenmesh frees it
// again while unwinding (a double free, SIGSEGV). Throwing without freeing lets the destructor
// free once. This file must not include tetgen.h, which holds the inline original.
class tetgenmesh;

void terminatetetgen(tetgenmesh*, int x) { throw x; }

namespace tetcast::detail {
// Referenced from tetgen_bridge.cpp so that linking the static library always pulls this
// object (and the definition above) into the executable or module.
int tetgenTerminateFixAnchor() { return 0; }
}  // namespace tetcast::detail
