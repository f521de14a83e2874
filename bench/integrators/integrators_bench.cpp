// bench_integrators [rays] [segments per ray]: for each integrator kind, the time per segment
// (median of 5 passes over all rays, one thread, thread CPU time so that other processes on a
// shared machine distort it less) and the error against the reference kind,
// per segment (fresh accumulator) and per whole ray (max abs and RMSE over R, G, B, A).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include <tetcast/render/integrator.h>
#include <tetcast/render/transfer_function.h>

#include "support/bench_timing.h"
#include "support/transfer_functions.h"  // shared with the tests

using namespace tetcast;
using namespace tetcast::test;

namespace {

struct Segment {
    double vf, vb, len;
};

struct Scenario {
    const char* name;
    TransferFunction tf;
    double lenMin, lenMax;  ///< segment lengths, uniform
};

/// Rays as random walks of the scalar (as through a mesh: small steps per tet).
std::vector<std::vector<Segment>> makeRays(int rays, int perRay, double lenMin, double lenMax,
                                           unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uni(0, 1);
    std::normal_distribution<double> step(0, 0.03);
    std::vector<std::vector<Segment>> out(rays);
    for (auto& ray : out) {
        double v = uni(rng);
        for (int i = 0; i < perRay; ++i) {
            const double next = std::clamp(v + step(rng), 0.0, 1.0);
            ray.push_back({v, next, lenMin + (lenMax - lenMin) * uni(rng)});
            v = next;
        }
    }
    return out;
}

double nsPerSegment(const SegmentIntegrator& in, const std::vector<std::vector<Segment>>& rays,
                    int passes, double& sink) {
    std::size_t count = 0;
    for (const auto& r : rays) count += r.size();
    std::vector<double> times;
    for (int p = 0; p < passes; ++p) {
        const double t0 = bench::threadCpuSeconds();
        for (const auto& ray : rays) {
            RayAccumulator acc;
            for (const Segment& s : ray) in.integrate(s.vf, s.vb, s.len, acc);
            sink += acc.r + acc.g + acc.b + acc.transmittance;
        }
        times.push_back(1e9 * (bench::threadCpuSeconds() - t0) / double(count));
    }
    return bench::median(times);
}

struct ErrorStats {
    double maxAbs = 0, sumSq = 0;
    std::size_t n = 0;
    void add(const RayAccumulator& x, const RayAccumulator& r) {
        for (double d : {x.r - r.r, x.g - r.g, x.b - r.b, x.transmittance - r.transmittance}) {
            maxAbs = std::max(maxAbs, std::fabs(d));
            sumSq += d * d;
            ++n;
        }
    }
    double rmse() const { return n ? std::sqrt(sumSq / n) : 0; }
};

}  // namespace

int main(int argc, char** argv) {
    const int rays = argc > 1 ? std::atoi(argv[1]) : 2000;
    const int perRay = argc > 2 ? std::atoi(argv[2]) : 100;
    // Optical depth per segment: thin ~0.003-0.04, dense ~0.1-12 (closed-form branch often).
    Scenario scenarios[] = {
        {"smooth-thin", smoothTf(2.0), 0.005, 0.02},
        {"smooth-dense", smoothTf(60.0), 0.005, 0.1},
        {"spike", hazeSpikeTf(400.0), 0.005, 0.02},
    };
    const char* kinds[] = {"constant",  "exact",      "preintegrated", "preintegrated:1024",
                           "sampled:4", "sampled:16", "reference"};
    double sink = 0;
    std::printf("%d rays x %d segments, 1 thread; time: median of 5 passes (reference: 1)\n", rays,
                perRay);
    for (const Scenario& sc : scenarios) {
        const auto raysData = makeRays(rays, perRay, sc.lenMin, sc.lenMax, 42);
        const SegmentIntegrator ref(sc.tf, IntegratorSpec::parse("reference"));
        // Reference results once, per segment and per ray.
        std::vector<RayAccumulator> refSeg, refRay;
        for (const auto& ray : raysData) {
            RayAccumulator whole;
            for (const Segment& s : ray) {
                RayAccumulator one;
                ref.integrate(s.vf, s.vb, s.len, one);
                refSeg.push_back(one);
                ref.integrate(s.vf, s.vb, s.len, whole);
            }
            refRay.push_back(whole);
        }
        std::printf("\n%s\n", sc.name);
        std::printf("%-20s %9s %7s | %-21s | %-21s\n", "kind", "ns/seg", "ratio",
                    "segment maxabs  rmse", "ray maxabs      rmse");
        double constantNs = 0;
        for (const char* kind : kinds) {
            const SegmentIntegrator in(sc.tf, IntegratorSpec::parse(kind));
            const bool isRef = std::string(kind) == "reference";
            const double ns = nsPerSegment(in, raysData, isRef ? 1 : 5, sink);
            if (std::string(kind) == "constant") constantNs = ns;
            ErrorStats seg, ray;
            std::size_t k = 0;
            for (std::size_t r = 0; r < raysData.size(); ++r) {
                RayAccumulator whole;
                for (const Segment& s : raysData[r]) {
                    RayAccumulator one;
                    in.integrate(s.vf, s.vb, s.len, one);
                    seg.add(one, refSeg[k++]);
                    in.integrate(s.vf, s.vb, s.len, whole);
                }
                ray.add(whole, refRay[r]);
            }
            std::printf("%-20s %9.1f %7.2f | %9.2e %9.2e | %9.2e %9.2e\n", kind, ns,
                        ns / constantNs, seg.maxAbs, seg.rmse(), ray.maxAbs, ray.rmse());
        }
    }
    std::printf("\n(checksum %g)\n", sink);
    return 0;
}
