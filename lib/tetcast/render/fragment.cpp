#include <tetcast/render/fragment.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <tetcast/core/error.h>

namespace tetcast {

std::uint64_t compositeFragments(std::vector<Fragment>& fragments, std::uint64_t firstPixel,
                                 std::uint64_t numPixels, float* rgba) {
    for (const Fragment& f : fragments)
        if (f.pixel < firstPixel || f.pixel >= firstPixel + numPixels)
            fail<ValueError>("fragment of pixel ", f.pixel, " outside pixels ", firstPixel, "..",
                             firstPixel + numPixels - 1);
    // Counting sort by pixel (stable: each pixel's fragments keep their order), then each
    // pixel's few fragments by depth, stably: O(n), where a comparison sort of the band was
    // most of the compositing time (1M fragments at 1024^2).
    std::vector<std::uint32_t> start(std::size_t(numPixels) + 1, 0);
    for (const Fragment& f : fragments) ++start[std::size_t(f.pixel - firstPixel) + 1];
    for (std::size_t p = 0; p < numPixels; ++p) start[p + 1] += start[p];
    {
        std::vector<Fragment> sorted(fragments.size());
        std::vector<std::uint32_t> cursor(start.begin(), start.end() - 1);
        for (const Fragment& f : fragments) sorted[cursor[std::size_t(f.pixel - firstPixel)]++] = f;
        fragments.swap(sorted);
    }
    std::uint64_t nan = 0;
    for (std::size_t p = 0; p < numPixels; ++p) {
        Fragment* b = fragments.data() + start[p];
        Fragment* e = fragments.data() + start[p + 1];
        float* px = rgba + 4 * p;
        if (b == e) {
            px[0] = px[1] = px[2] = px[3] = 0.f;
            continue;
        }
        // Insertion sort: stable, and a pixel has a handful of fragments.
        for (Fragment* i = b + 1; i < e; ++i) {
            const Fragment x = *i;
            Fragment* j = i;
            for (; j > b &&
                   (x.tIn < (j - 1)->tIn || (x.tIn == (j - 1)->tIn && x.tOut < (j - 1)->tOut));
                 --j)
                *j = *(j - 1);
            *j = x;
        }
        double r = 0, g = 0, bl = 0, t = 1;
        for (const Fragment* f = b; f < e; ++f) {
            r += t * f->r;
            g += t * f->g;
            bl += t * f->b;
            t *= f->transmittance;
        }
        px[0] = float(r);
        px[1] = float(g);
        px[2] = float(bl);
        px[3] = float(1.0 - t);
        if (!(std::isfinite(px[0]) && std::isfinite(px[1]) && std::isfinite(px[2]) &&
              std::isfinite(px[3])))
            ++nan;
    }
    return nan;
}

}  // namespace tetcast
