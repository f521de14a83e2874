/// @file fuzz_exr.cpp
/// @brief EXR frames as `render --resume` meets them: isCompleteExr(path, width, height)
/// checks the header's data window against the scene's image, then decodes every pixel
/// (OpenEXR). The seeds are kExrSeedWidth x kExrSeedHeight, so mutations reach the decoder.
/// The check never throws (it answers "render again"); crashes, sanitizer reports, hangs and
/// allocations over the limit are the findings.
#include <tetcast/render/exr_io.h>

#include "exr_seed_size.h"
#include "fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace tetcast;
    const std::string& path = fuzz::inputFile(data, size, ".exr");
    (void)isCompleteExr(path, fuzz::kExrSeedWidth, fuzz::kExrSeedHeight);
    return 0;
}
