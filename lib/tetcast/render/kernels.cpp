#include <tetcast/render/detail/kernels.h>

namespace tetcast::kernels {

namespace {
#define TETCAST_KERNEL_TABLE(level, ns)                                              \
    Table {                                                                          \
        level, ns::kLaneSteps, &ns::castTile, &ns::computeVdfi, &ns::integrateBatch, \
            &ns::integrateLanes                                                      \
    }
#if defined(TETCAST_ISA_NATIVE)
const Table kNative = TETCAST_KERNEL_TABLE(bestIsa(), isa_native);
#else
const Table kTables[3] = {TETCAST_KERNEL_TABLE(IsaLevel::Sse4, isa_sse4),
                          TETCAST_KERNEL_TABLE(IsaLevel::Avx2, isa_avx2),
                          TETCAST_KERNEL_TABLE(IsaLevel::Avx512, isa_avx512)};
#endif
}  // namespace

const Table& active() {
#if defined(TETCAST_ISA_NATIVE)
    activeIsa();  // TETCAST_ISA may name a level this build lacks: an error
    return kNative;
#else
    return kTables[int(activeIsa())];
#endif
}

}  // namespace tetcast::kernels
