#include <tetcast/render/fragment.h>

#include <algorithm>
#include <cmath>

#include <tetcast/core/error.h>

namespace tetcast {

std::uint64_t compositeFragments(std::vector<Fragment>& fragments, std::uint64_t firstPixel,
                                 std::uint64_t numPixels, float* rgba) {
    for (const Fragment& f : fragments)
        if (f.pixel < firstPixel || f.pixel >= firstPixel + numPixels)
            fail<ValueError>("fragment of pixel ", f.pixel, " outside pixels ", firstPixel, "..",
                             firstPixel + numPixels - 1);
    std::stable_sort(fragments.begin(), fragments.end(), [](const Fragment& a, const Fragment& b) {
        if (a.pixel != b.pixel) return a.pixel < b.pixel;
        if (a.tIn != b.tIn) return a.tIn < b.tIn;
        return a.tOut < b.tOut;
    });
    std::fill(rgba, rgba + 4 * numPixels, 0.f);
    std::uint64_t nan = 0;
    std::size_t i = 0;
    while (i < fragments.size()) {
        const std::uint32_t p = fragments[i].pixel;
        double r = 0, g = 0, b = 0, t = 1;
        for (; i < fragments.size() && fragments[i].pixel == p; ++i) {
            const Fragment& f = fragments[i];
            r += t * f.r;
            g += t * f.g;
            b += t * f.b;
            t *= f.transmittance;
        }
        float* px = rgba + 4 * (p - firstPixel);
        px[0] = float(r);
        px[1] = float(g);
        px[2] = float(b);
        px[3] = float(1.0 - t);
        if (!(std::isfinite(px[0]) && std::isfinite(px[1]) && std::isfinite(px[2]) &&
              std::isfinite(px[3])))
            ++nan;
    }
    return nan;
}

}  // namespace tetcast
