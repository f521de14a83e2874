// bench_accuracy: speed against error of every integrator (and of the traversal methods) on a
// set of scenes, against the renderer's own `reference` integrator (double-precision adaptive
// quadrature per piece, same traversal). Not a test.
//
//   bench_accuracy [--out DIR] [--size PIXELS] [--runs N] [--threads T] [--data DIR] [--quick]
//
// --data DIR: the folder holding data/meshes/knot1.off (default: CGAL's data set, extracted
// from Debian's libcgal-demo at configure time).
//
// Per scene and integrator (method group) and per method (integrator exact): the median of N
// renders in this process, side by side (wall time of render(), and its cast part), crossings,
// lost and NaN rays, and the error of R, G, B, A over all pixels: max abs, RMSE, PSNR (peak 1,
// the largest possible value of a premultiplied channel under these TFs' colours <= 1), and the
// 99.9th percentile of the abs error. Writes DIR/accuracy.csv and DIR/accuracy.md.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/core/parallel.h>
#include <tetcast/import/surface_reader.h>
#include <tetcast/render/renderer.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/topology.h>
#include <tetcast/tet/validation.h>
#include <tetcast/tetgen/tetgen_bridge.h>

#include "render/reference.h"  // the tests' brute-force double-precision renderer
#include "support/bench_timing.h"
#include "support/transfer_functions.h"

using namespace tetcast;
using namespace tetcast::test;

namespace {

struct Options {
    std::string out = "accuracy-out";
    std::string data = TETCAST_REAL_MESH_ROOT;
    int size = 256;
    int runs = 3;
    int threads = 0;
    bool quick = false;
};

struct BenchScene {
    std::string name, what;
    TetMesh mesh;
    Topology topo;
    RenderSettings settings;
};

Camera perspective(Vec3d eye, Vec3d target, double fov = 35) {
    Camera c;
    c.eye = eye;
    c.target = target;
    c.up = {0, 0, 1};
    c.fovY = fov;
    return c;
}

double smoothField(const Vec3d& q) {
    return 0.5 + 0.25 * std::sin(3.1 * q.x + 0.4) * std::cos(2.3 * q.y - 0.2) + 0.2 * q.z;
}

void prepare(BenchScene& s, const Options& o) {
    ValidationOptions vo;
    vo.threads = o.threads;
    validateMesh(s.mesh, vo, &s.topo);
    s.settings.width = s.settings.height = o.size;
    s.settings.options.threads = o.threads;
}

std::vector<BenchScene> makeScenes(const Options& o) {
    std::vector<BenchScene> scenes;
    const int ballN = o.quick ? 8 : 12;  // (2n)^3 * 6 tets: 82944 at n = 12
    auto ballScene = [&](const std::string& name, const std::string& what, TransferFunction tf,
                         bool cell) {
        BenchScene s;
        s.name = name;
        s.what = what;
        s.mesh = makeBall(ballN, 1.0);
        addPointField(s.mesh, "f", smoothField);
        addCellField(s.mesh, "cell", smoothField);
        s.settings.camera = perspective({2.6, -3.1, 1.9}, {0, 0, 0}, 30);
        s.settings.field = cell ? "cell" : "f";
        s.settings.transferFunction = std::move(tf);
        prepare(s, o);
        scenes.push_back(std::move(s));
    };
    ballScene("smooth", "ball, smooth field, smooth TF, sigma scale 2", smoothTf(2.0), false);
    ballScene("spike", "ball, smooth field, spike TF (width 1e-3)", hazeSpikeTf(40.0), false);
    ballScene("step", "ball, smooth field, step TF (jump over 1e-4)", narrowStepTf(3.0), false);
    ballScene("high_ext", "ball, smooth TF, sigma scale 200 (opaque)", smoothTf(200.0), false);
    ballScene("low_ext", "ball, smooth TF, sigma scale 0.02 (faint)", smoothTf(0.02), false);
    ballScene("cell", "ball, cell data, smooth TF, sigma scale 2", smoothTf(2.0), true);
    {
        // H1: axis-aligned orthographic view of a Kuhn grid, pixel centres on the lattice.
        const int n = o.quick ? 16 : 24;
        BenchScene s;
        s.name = "kuhn_axis";
        s.what = "Kuhn " + std::to_string(n) +
                 "^3 grid, axis-aligned ortho rays through vertices and edges";
        s.mesh = makeBoxGrid(n, n, n, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);
        addPointField(s.mesh, "f",
                      [](const Vec3d& q) { return 0.15 + 0.3 * q.x + 0.45 * q.y + 0.1 * q.z; });
        // Pitch 1/(4n); the half-pitch shift puts the pixel centres of an even image on the
        // lattice.
        const double pitch = 1.0 / (4.0 * n), shift = o.size % 2 ? 0.0 : 0.5 * pitch;
        Camera c;
        c.eye = {0.5 + shift, 0.5 + shift, 3};
        c.target = {0.5 + shift, 0.5 + shift, 0};
        c.up = {0, 1, 0};
        c.orthographic = true;
        c.orthoHeight = o.size * pitch;
        s.settings.camera = c;
        s.settings.field = "f";
        s.settings.transferFunction = smoothTf(3.0);
        prepare(s, o);
        scenes.push_back(std::move(s));
    }
    {
        BenchScene s;
        s.name = "knot1";
        s.what = "torus knot knot1.off, TetGen (q2, max volume)";
        if (o.data.empty())
            fail<IoError>(
                "knot1.off: install the Debian package libcgal-demo and re-run cmake, "
                "or give --data DIR (holding data/meshes/knot1.off)");
        const SurfaceMesh surf = readSurface(o.data + "/data/meshes/knot1.off");
        Bounds3d b;
        for (const Vec3d& p : surf.points) b.extend(p);
        const Vec3d ext = b.hi - b.lo;
        const double size = std::max({ext.x, ext.y, ext.z});
        TetgenOptions to;
        to.preserveSurface = true;
        to.radiusEdgeRatio = 2.0;
        to.maxVolume = ext.x * ext.y * ext.z * (o.quick ? 2e-5 : 2e-6);
        s.mesh = tetrahedralize(surf, to);
        const Vec3d c = (b.lo + b.hi) * 0.5;
        addPointField(s.mesh, "f",
                      [&](const Vec3d& q) { return smoothField((q - c) * (2.0 / size)); });
        s.settings.camera = perspective(c + Vec3d{0.4, -0.5, 1.5} * size, c, 40);
        s.settings.field = "f";
        s.settings.transferFunction = smoothTf(20.0 / size);
        prepare(s, o);
        scenes.push_back(std::move(s));
    }
    {
        const int n = o.quick ? 16 : 24;
        const Vec3d off{1e6, 1e6, 1e6};
        const double h = 1e-3 * n;
        BenchScene s;
        s.name = "far_origin";
        s.what = "Kuhn " + std::to_string(n) + "^3 grid of 1e-3 cells at (1e6, 1e6, 1e6)";
        s.mesh = makeBoxGrid(n, n, n, off, off + Vec3d{h, h, h}, CubeSplit::Six);
        addPointField(s.mesh, "f", [&](const Vec3d& q) {
            return smoothField((q - off) * (2.0 / h) - Vec3d{1, 1, 1});
        });
        const Vec3d c = off + Vec3d{h, h, h} * 0.5;
        s.settings.camera = perspective(c + Vec3d{1.3, -1.6, 1.1} * h, c, 40);
        s.settings.field = "f";
        s.settings.transferFunction = smoothTf(3.0 / h);
        prepare(s, o);
        scenes.push_back(std::move(s));
    }
    return scenes;
}

struct Metrics {
    double maxAbs = 0, rmse = 0, psnr = INFINITY, p999 = 0;
};

Metrics compare(const Image& a, const Image& ref) {
    std::vector<double> err(a.rgba.size());
    double sq = 0;
    for (std::size_t k = 0; k < a.rgba.size(); ++k) {
        double d = std::fabs(double(a.rgba[k]) - double(ref.rgba[k]));
        if (std::isnan(d)) d = INFINITY;
        err[k] = d;
        sq += d * d;
    }
    Metrics m;
    const double mse = sq / double(err.size());
    m.rmse = std::sqrt(mse);
    m.psnr = mse > 0 ? 10 * std::log10(1.0 / mse) : INFINITY;
    m.maxAbs = *std::max_element(err.begin(), err.end());
    const std::size_t q =
        std::min(err.size() - 1, std::size_t(std::ceil(0.999 * double(err.size()))) - 1);
    std::nth_element(err.begin(), err.begin() + std::ptrdiff_t(q), err.end());
    m.p999 = err[q];
    return m;
}

/// Max abs error of `img` against the brute-force reference of tests/render/reference.h (clips
/// each ray against every tet, no traversal, double precision) on every `stride`-th pixel in
/// each direction: catches errors of the traversal and of the float view geometry that the
/// renderer's `reference` integrator shares with the others.
double bruteForceMaxAbs(const TetMesh& mesh, const RenderSettings& s,
                        const std::vector<const Image*>& imgs,
                        const std::vector<std::pair<int, int>>& pixels, int threads,
                        std::vector<double>& worstOut) {
    const CameraFrame cam(s.camera, s.width, s.height);
    const ScalarField* field = mesh.findField(s.field);
    const std::size_t nImg = imgs.size();
    std::vector<double> worst(pixels.size() * nImg, 0.0);
    parallelFor(
        0, std::int64_t(pixels.size()), 4,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t q = b; q < e; ++q) {
                const int i = pixels[std::size_t(q)].first, j = pixels[std::size_t(q)].second;
                std::array<double, 4> want[3];
                for (int k = -1; k <= 1; ++k) {
                    const double X = cam.screenX(i) + k * 1e-7 * cam.halfH;
                    const double Y = cam.screenY(j) + k * 1e-7 * cam.halfH;
                    want[k + 1] = reftest::integrateIntervals(
                        reftest::clipRay(mesh, *field, cam.origin(X, Y),
                                         normalize(cam.rawDirection(X, Y))),
                        s.transferFunction);
                }
                for (std::size_t m = 0; m < nImg; ++m) {
                    const float* px = imgs[m]->pixel(i, j);
                    // The ray and two rays offset diagonally by 1e-7 of the screen: a ray in a face
                    // plane may match either one-sided limit.
                    double best = INFINITY;
                    for (int k = 0; k < 3; ++k) {
                        double err = 0;
                        for (int c = 0; c < 4; ++c) {
                            double d = std::fabs(double(px[c]) - want[k][std::size_t(c)]);
                            if (std::isnan(d)) d = INFINITY;
                            err = std::max(err, d);
                        }
                        best = std::min(best, err);
                    }
                    worst[std::size_t(q) * nImg + m] = best;
                }
            }
        },
        threads);
    worstOut.assign(nImg, 0.0);
    for (std::size_t q = 0; q < pixels.size(); ++q)
        for (std::size_t m = 0; m < nImg; ++m)
            worstOut[m] = std::max(worstOut[m], worst[q * nImg + m]);
    return *std::max_element(worstOut.begin(), worstOut.end());
}

struct Row {
    std::string scene, integrator, method;
    std::size_t tets = 0;
    int pixels = 0;
    double medianMs = 0, castMs = 0, nsPerCrossing = 0;
    std::uint64_t rays = 0, crossings = 0, lost = 0, nan = 0;
    Metrics m;
    bool bitsEqualGroup = true;
};

std::string fmt(const char* f, double x) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, x);
    return buf;
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        auto next = [&]() -> std::string {
            if (k + 1 >= argc) {
                std::fprintf(stderr, "bench_accuracy: %s needs a value\n", a.c_str());
                std::exit(2);
            }
            return argv[++k];
        };
        if (a == "--out")
            o.out = next();
        else if (a == "--size")
            o.size = std::atoi(next().c_str());
        else if (a == "--runs")
            o.runs = std::atoi(next().c_str());
        else if (a == "--threads")
            o.threads = std::atoi(next().c_str());
        else if (a == "--data")
            o.data = next();
        else if (a == "--quick")
            o.quick = true;
        else {
            std::fprintf(
                stderr,
                "usage: bench_accuracy [--out DIR] [--size PIXELS] [--runs N] [--threads T] "
                "[--data DIR] [--quick]\n");
            return 2;
        }
    }
    if (o.size < 8 || o.size > 4096 || o.runs < 1 || o.runs > 100) {
        std::fprintf(stderr, "bench_accuracy: size must be 8..4096 and runs 1..100\n");
        return 2;
    }
    try {
        const std::vector<std::string> integrators = {
            "reference",          "exact",     "constant",   "preintegrated",
            "preintegrated:1024", "sampled:4", "sampled:16", "sampled:64"};
        const TraversalMethod methods[] = {TraversalMethod::Bunyk, TraversalMethod::Vf,
                                           TraversalMethod::Index, TraversalMethod::Group,
                                           TraversalMethod::Lanes};
        std::filesystem::create_directories(o.out);
        std::vector<BenchScene> scenes = makeScenes(o);
        std::vector<Row> rows;
        std::vector<double> bruteErr, bruteErrLanes;
        const int bruteStride = 8;
        for (BenchScene& sc : scenes) {
            std::fprintf(stderr, "scene %s: %zu tets\n", sc.name.c_str(), sc.mesh.numTets());
            Renderer renderer(sc.mesh, sc.topo);
            struct Config {
                std::string integrator;
                TraversalMethod method;
            };
            std::vector<Config> configs;
            for (const auto& i : integrators) configs.push_back({i, TraversalMethod::Group});
            for (TraversalMethod m : methods)
                if (m != TraversalMethod::Group) configs.push_back({"exact", m});
            std::vector<Image> images(configs.size());
            std::vector<std::vector<double>> wall(configs.size()), cast(configs.size());
            std::vector<RenderStats> stats(configs.size());
            // Runs interleaved (config after config, then again), so drift on a shared machine
            // spreads over all configurations alike.
            for (int run = 0; run < o.runs; ++run)
                for (std::size_t c = 0; c < configs.size(); ++c) {
                    RenderSettings s = sc.settings;
                    s.options.integrator = IntegratorSpec::parse(configs[c].integrator);
                    s.options.method = configs[c].method;
                    RenderStats st;
                    const auto t0 = std::chrono::steady_clock::now();
                    Image img = renderer.render(s, &st);
                    wall[c].push_back(
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
                            .count());
                    cast[c].push_back(st.castSeconds);
                    if (run == 0) {
                        images[c] = std::move(img);
                        stats[c] = st;
                    }
                }
            std::size_t groupExact = 1, lanesExact = 0;
            for (std::size_t c = 0; c < configs.size(); ++c)
                if (configs[c].method == TraversalMethod::Lanes) lanesExact = c;
            // The brute-force reference on every bruteStride-th pixel, and on every pixel where
            // group and lanes differ by more than 2e-6: there the image is sensitive to where a
            // ray crosses a face (a narrow transfer-function feature), which a sparse sample
            // misses.
            std::vector<std::pair<int, int>> pixels;
            const Image& gi = images[groupExact];
            const Image& li = images[lanesExact];
            for (int j = 0; j < gi.height; ++j)
                for (int i = 0; i < gi.width; ++i) {
                    double d = 0;
                    for (int c = 0; c < 4; ++c)
                        d = std::max(d, std::fabs(double(gi.pixel(i, j)[c]) - li.pixel(i, j)[c]));
                    if ((i % bruteStride == 0 && j % bruteStride == 0) || d > 2e-6)
                        pixels.emplace_back(i, j);
                }
            std::vector<double> worstPer;
            bruteForceMaxAbs(sc.mesh, sc.settings, {&gi, &li}, pixels, o.threads, worstPer);
            bruteErr.push_back(worstPer[0]);
            bruteErrLanes.push_back(worstPer[1]);
            std::fprintf(stderr,
                         "  exact vs brute-force reference (%zu pixels): group %.3g, lanes %.3g\n",
                         pixels.size(), worstPer[0], worstPer[1]);
            for (std::size_t c = 0; c < configs.size(); ++c) {
                Row r;
                r.scene = sc.name;
                r.integrator = configs[c].integrator;
                r.method = methodName(configs[c].method);
                r.tets = sc.mesh.numTets();
                r.pixels = sc.settings.width * sc.settings.height;
                r.medianMs = 1e3 * bench::median(wall[c]);
                r.castMs = 1e3 * bench::median(cast[c]);
                r.rays = stats[c].rays;
                r.crossings = stats[c].crossings;
                r.nsPerCrossing = r.crossings ? 1e6 * r.castMs / double(r.crossings) : 0;
                r.lost = stats[c].lostRays;
                r.nan = stats[c].nanPixels;
                r.m = compare(images[c], images[0]);
                if (configs[c].integrator == "exact")
                    r.bitsEqualGroup =
                        0 == std::memcmp(images[c].rgba.data(), images[groupExact].rgba.data(),
                                         images[c].rgba.size() * sizeof(float));
                std::fprintf(stderr, "  %-20s %-6s %9.1f ms  max %.3g  rmse %.3g\n",
                             r.integrator.c_str(), r.method.c_str(), r.medianMs, r.m.maxAbs,
                             r.m.rmse);
                rows.push_back(r);
            }
        }

        // CSV
        std::ostringstream csv;
        csv << "scene,tets,pixels,integrator,method,median_ms,cast_ms,crossings,ns_per_crossing,"
               "max_abs,rmse,psnr_peak1,p999_abs,lost_rays,nan_pixels,bits_equal_group\n";
        for (const Row& r : rows)
            csv << r.scene << ',' << r.tets << ',' << r.pixels << ',' << r.integrator << ','
                << r.method << ',' << fmt("%.3f", r.medianMs) << ',' << fmt("%.3f", r.castMs) << ','
                << r.crossings << ',' << fmt("%.2f", r.nsPerCrossing) << ','
                << fmt("%.4g", r.m.maxAbs) << ',' << fmt("%.4g", r.m.rmse) << ','
                << fmt("%.2f", r.m.psnr) << ',' << fmt("%.4g", r.m.p999) << ',' << r.lost << ','
                << r.nan << ',' << (r.bitsEqualGroup ? 1 : 0) << '\n';

        // Markdown
        std::ostringstream md;
        const int threads = resolveThreadCount(o.threads);
        md << "# Speed against error (bench_accuracy)\n\n"
           << "Image " << o.size << "x" << o.size << ", " << threads << " threads, median of "
           << o.runs
           << " renders per configuration (interleaved, one process). Error over R, G, B, A of all "
              "pixels "
              "against the `reference` integrator (same traversal); PSNR with peak 1. Compiler: "
#ifdef __VERSION__
           << "g++ " << __VERSION__
#endif
           << ", -O3 -march=native -ffp-contract=off.\n\n";
        for (const BenchScene& sc : scenes)
            md << "- **" << sc.name << "**: " << sc.what << ", " << sc.mesh.numTets() << " tets\n";
        md << "\n| scene | integrator | method | ms | ns/crossing | max abs | RMSE | PSNR | p99.9 "
              "| lost | NaN |\n"
              "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
        for (const Row& r : rows)
            md << "| " << r.scene << " | " << r.integrator << " | " << r.method
               << (r.bitsEqualGroup || r.method == "lanes" ? "" : " (bits differ!)") << " | "
               << fmt("%.1f", r.medianMs) << " | " << fmt("%.1f", r.nsPerCrossing) << " | "
               << fmt("%.2e", r.m.maxAbs) << " | " << fmt("%.2e", r.m.rmse) << " | "
               << fmt("%.1f", r.m.psnr) << " | " << fmt("%.2e", r.m.p999) << " | " << r.lost
               << " | " << r.nan << " |\n";
        md << "\n## Targets\n\nexact: max abs error against the `reference` integrator (all "
              "pixels, same "
              "traversal as group) and against the brute-force reference of "
              "tests/render/reference.h "
              "(every "
           << bruteStride
           << "th pixel in x and y, and every pixel where group and lanes differ by more than 2e-6;"
              " clips each ray against every tet in double, no traversal; a pixel may match either"
              " one-sided limit, rays offset by 1e-7 of the screen), for group and for lanes (the"
              " default method)."
              " Time ratios: median wall time of render() and of its cast part (group).\n\n"
              "| scene | exact max abs (group) | group vs brute force | lanes vs brute force | "
              "<= 1e-5 (group, lanes) | exact / constant | cast only |\n"
              "|---|---:|---:|---:|---|---:|---:|\n";
        double worstRatio = 0, worstErr = 0, worstLanes = 0;
        for (std::size_t si = 0; si < scenes.size(); ++si) {
            const BenchScene& sc = scenes[si];
            const Row *ex = nullptr, *co = nullptr;
            for (const Row& r : rows)
                if (r.scene == sc.name && r.method == "group") {
                    if (r.integrator == "exact") ex = &r;
                    if (r.integrator == "constant") co = &r;
                }
            const double ratio = ex->medianMs / co->medianMs;
            const double err = std::max(ex->m.maxAbs, bruteErr[si]);
            worstRatio = std::max(worstRatio, ratio);
            worstErr = std::max(worstErr, err);
            worstLanes = std::max(worstLanes, bruteErrLanes[si]);
            auto verdict = [](double e) { return e <= 1e-5 ? std::string("yes") : "**no**"; };
            md << "| " << sc.name << " | " << fmt("%.2e", ex->m.maxAbs) << " | "
               << fmt("%.2e", bruteErr[si]) << " | " << fmt("%.2e", bruteErrLanes[si]) << " | "
               << verdict(err) << ", " << verdict(bruteErrLanes[si]) << " | " << fmt("%.2f", ratio)
               << " | " << fmt("%.2f", ex->castMs / co->castMs) << " |\n";
        }
        md << "\nWorst exact max abs error: group " << fmt("%.2e", worstErr) << ", lanes "
           << fmt("%.2e", worstLanes) << "; worst exact/constant frame-time ratio "
           << fmt("%.2f", worstRatio) << ".\n";

        writeBytesAtomically(o.out + "/accuracy.csv", csv.str());
        writeBytesAtomically(o.out + "/accuracy.md", md.str());
        std::fprintf(stderr, "wrote %s/accuracy.csv and accuracy.md\n", o.out.c_str());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_accuracy: %s\n", e.what());
        return 1;
    }
    return 0;
}
