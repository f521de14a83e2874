// Issue 23: every degenerate configuration of degenerate_cases.h, rendered with every method,
// against the brute-force double reference (reference.h: per-tet plane clipping, no traversal,
// none of the walk's predicates). Targets: max abs error <= 1e-6 for lanes (the default) and
// <= 1e-5 for every method, no lost ray, no NaN, no degenerate exit on a mesh without flat
// tets; the VDFI methods give the same bits, and every method the same bits on 1 and 2 threads.
//
// A ray that lies in a plane of the hull (an eye on the boundary, a pixel centre on a boundary
// plane) has two answers: in or out of the mesh. The walk's tie rule shifts the ray by an
// infinitesimal along r, then u (tet_walk.cpp, rule 2): a pixel passes if it matches the
// reference of the ray itself or of that ray shifted by 1e-9 of the image along r and 1e-11
// along u (elsewhere the two agree: the integral is continuous in the ray).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>

#include "degenerate_cases.h"
#include "reference.h"

using namespace tetcast;
using namespace tetcast::degen;

namespace {

constexpr TraversalMethod kMethods[] = {TraversalMethod::Bunyk, TraversalMethod::Vf,
                                        TraversalMethod::Index, TraversalMethod::Group,
                                        TraversalMethod::Lanes};

// The reference image of the rays at screen (X + dx, Y + dy).
Image referenceShifted(const PreparedMesh& p, const RenderSettings& s, double dx, double dy) {
    const CameraFrame cam(s.camera, s.width, s.height);
    const ScalarField* field = p.mesh.findField(s.field);
    Image img(s.width, s.height);
    for (int j = 0; j < s.height; ++j)
        for (int i = 0; i < s.width; ++i) {
            const double X = cam.screenX(i) + dx, Y = cam.screenY(j) + dy;
            const auto rgba = reftest::integrateIntervals(
                reftest::clipRay(p.mesh, *field, cam.origin(X, Y),
                                 normalize(cam.rawDirection(X, Y))),
                s.transferFunction);
            for (int c = 0; c < 4; ++c) img.pixel(i, j)[c] = float(rgba[std::size_t(c)]);
        }
    return img;
}

struct PixelError {
    double worst = 0;
    int i = -1, j = -1;
};

// Per pixel the smaller of the errors against the two references; the largest over the image
// (NaN: infinite).
PixelError errorAgainst(const Image& img, const Image& ref, const Image& alt) {
    PixelError e;
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
            double a = 0, b = 0;
            for (int c = 0; c < 4; ++c) {
                const double x = img.pixel(i, j)[c];
                if (std::isnan(x)) a = b = INFINITY;
                a = std::max(a, std::fabs(x - ref.pixel(i, j)[c]));
                b = std::max(b, std::fabs(x - alt.pixel(i, j)[c]));
            }
            const double m = std::min(a, b);
            if (m > e.worst || e.i < 0) e = {m, i, j};
        }
    return e;
}

struct FamilyResult {
    int cases = 0;
    std::uint64_t rays = 0;
    std::map<std::string, double> worst;  // per method
};

void runSeed(std::uint64_t seed, std::map<std::string, FamilyResult>& families) {
    const std::vector<DegenerateCase> cases = degenerateCases(seed);
    int index = 0;
    const char* only = std::getenv("DEGEN_ONLY");  // a substring of "family: name", to debug
    for (const DegenerateCase& c : cases) {
        if (only && (c.family + ": " + c.name).find(only) == std::string::npos) continue;
        SCOPED_TRACE(c.family + ": " + c.name + " (seed " + std::to_string(seed) + ")");
        const PreparedMesh& p = *c.mesh;
        const Image ref = referenceShifted(p, c.settings, 0, 0);
        const CameraFrame cam(c.settings.camera, c.settings.width, c.settings.height);
        // The shift: 1e-9 of the image, and at least a few ulps of an orthographic ray's origin.
        const double far = c.settings.camera.orthographic
                               ? 1e-15 * std::max({std::fabs(cam.eye.x), std::fabs(cam.eye.y),
                                                   std::fabs(cam.eye.z)})
                               : 0.0;
        const double dx = std::max(1e-9 * cam.halfW, far), dy = std::max(1e-11 * cam.halfH, far / 2);
        const Image alt = referenceShifted(p, c.settings, dx, dy);
        if (const char* px = std::getenv("DEGEN_PIXEL")) {
            int pi, pj;
            if (std::sscanf(px, "%d %d", &pi, &pj) == 2) {
                const double X = cam.screenX(pi), Y = cam.screenY(pj);
                std::printf("pixel %d %d: X %.9g Y %.9g (float %.9g %.9g)\n", pi, pj, X, Y, double(float(X)), double(float(Y)));
                for (const auto& iv : reftest::clipRay(p.mesh, *p.mesh.findField("f"), cam.origin(X, Y), normalize(cam.rawDirection(X, Y))))
                    std::printf("REF s %.17g .. %.17g v %.12g .. %.12g\n", iv.s0, iv.s1, iv.v0, iv.v1);
            }
        }
        FamilyResult& fr = families[c.family];
        ++fr.cases;
        fr.rays += std::uint64_t(c.settings.width) * std::uint64_t(c.settings.height);
        Renderer r(p.mesh, p.topo);
        Image firstVdfi;
        const bool threadCheck = index++ % 4 == 0;
        for (const TraversalMethod m : kMethods) {
            RenderSettings s = c.settings;
            s.options.method = m;
            RenderStats st;
            const Image img = r.render(s, &st);
            const std::string name = methodName(m);
            EXPECT_EQ(st.lostRays, 0u) << name;
            EXPECT_EQ(st.nanPixels, 0u) << name;
            if (p.report.zeroVolume == 0) {
                EXPECT_EQ(st.degenerateExits, 0u) << name;
            }
            const PixelError e = errorAgainst(img, ref, alt);
            const double tol = m == TraversalMethod::Lanes ? 1e-6 : 1e-5;
            EXPECT_LE(e.worst, tol) << name << " at pixel (" << e.i << ", " << e.j << ") of "
                                    << s.width << "x" << s.height << ": got alpha "
                                    << img.pixel(e.i, e.j)[3] << ", reference "
                                    << ref.pixel(e.i, e.j)[3];
            if (only && e.worst > tol)
                for (int j = 0; j < img.height; ++j)
                    for (int i = 0; i < img.width; ++i) {
                        const double d = std::fabs(img.pixel(i, j)[3] - ref.pixel(i, j)[3]);
                        if (d > tol)
                            std::printf("%s (%d,%d) got %.9g ref %.9g alt %.9g\n", name.c_str(), i,
                                        j, img.pixel(i, j)[3], ref.pixel(i, j)[3],
                                        alt.pixel(i, j)[3]);
                    }
            double& w = fr.worst[name];
            w = std::max(w, e.worst);
            if (m != TraversalMethod::Lanes) {
                if (firstVdfi.rgba.empty())
                    firstVdfi = img;
                else
                    EXPECT_EQ(0, std::memcmp(img.rgba.data(), firstVdfi.rgba.data(),
                                             img.rgba.size() * sizeof(float)))
                        << name << " differs from bunyk";
            }
            if (threadCheck) {
                s.options.threads = 1;
                const Image one = r.render(s);
                EXPECT_EQ(0, std::memcmp(img.rgba.data(), one.rgba.data(),
                                         img.rgba.size() * sizeof(float)))
                    << name << ": 1 and 2 threads differ";
            }
        }
    }
}

}  // namespace

TEST(DegenerateConfigurations, EveryFamilyEveryMethodAgainstTheReference) {
    std::map<std::string, FamilyResult> families;
    for (std::uint64_t seed : {1u, 2u}) runSeed(seed, families);
    int cases = 0;
    std::uint64_t rays = 0;
    for (const std::string& f : degenerateFamilies()) {
        ASSERT_TRUE(families.count(f)) << f;
        const FamilyResult& r = families[f];
        cases += r.cases;
        rays += r.rays;
        std::ostringstream os;
        os << r.cases << " cases, " << r.rays << " rays; worst";
        for (const auto& [m, w] : r.worst) os << " " << m << " " << w;
        std::printf("%-20s %s\n", f.c_str(), os.str().c_str());
        RecordProperty(f, os.str());
    }
    std::printf("total: %d cases, %llu rays (each with 5 methods)\n", cases,
                static_cast<unsigned long long>(rays));
}
