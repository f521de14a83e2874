// The TetGen 1.5 bridge: the only translation unit that includes tetgen.h.
//
// TetGen is driven through the library interface (TETLIBRARY): flat arrays in a tetgenio,
// a switch string, flat arrays out. Three facts of Debian's 1.5.0 shape this file (see
// docs/dependencies.md, TetGen):
//  * Errors throw an int. Debian's inline terminatetetgen() would free the mesh twice; our
//    replacement in terminate_fix.cpp throws without freeing (the anchor below pulls it in).
//  * A flat input trips an assertion (SIGABRT) that no handler can catch, so every input is
//    checked here first.
//  * The refinement callback is a plain function pointer without user data, and TetGen keeps
//    static tables that every run rewrites; so all calls are serialized by one mutex and the
//    callback reads its context from a thread_local pointer.
#include <tetcast/tetgen/tetgen_bridge.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>
#include <new>
#include <string>
#include <unordered_map>

#include <fcntl.h>
#include <unistd.h>

#include <tetgen.h>

#include <tetcast/core/error.h>

namespace tetcast {
namespace detail {
int tetgenTerminateFixAnchor();
}  // namespace detail

namespace {

// Keeps the replacement terminatetetgen() (terminate_fix.cpp) in every program that links us.
[[maybe_unused]] const int kTerminateFixLinked = detail::tetgenTerminateFixAnchor();

/// Thrown through TetGen by the refinement callback when the user's function throws.
constexpr int kCallbackFailed = 1000;

std::mutex gTetgenMutex;

struct RefineContext {
    const std::function<bool(const Vec3d&, const Vec3d&, const Vec3d&, const Vec3d&)>* refine;
    std::exception_ptr error;
};
thread_local RefineContext* tRefineContext = nullptr;

bool tetUnsuitable(REAL* pa, REAL* pb, REAL* pc, REAL* pd, REAL* /*elen*/, REAL /*vol*/) {
    RefineContext* ctx = tRefineContext;
    if (ctx == nullptr || !*ctx->refine) return false;
    try {
        return (*ctx->refine)(Vec3d(pa[0], pa[1], pa[2]), Vec3d(pb[0], pb[1], pb[2]),
                              Vec3d(pc[0], pc[1], pc[2]), Vec3d(pd[0], pd[1], pd[2]));
    } catch (...) {
        // Unwinding through TetGen is what its own errors do (the local tetgenmesh frees once).
        ctx->error = std::current_exception();
        throw kCallbackFailed;
    }
}

std::string tetgenErrorText(int code) {
    switch (code) {
        case 1:
            return "out of memory";
        case 2:
            return "internal error in TetGen (please report the input)";
        case 3:
            return "the surface intersects itself";
        case 4:
            return "an input feature is too small for the requested size";
        case 5:
            return "two input facets are too close to each other";
        case 10:
            return "invalid input (e.g. a degenerate or repeated triangle)";
        default:
            return "unknown TetGen error " + std::to_string(code);
    }
}

/// Points TetGen's stdout chatter at /dev/null for the duration of a call. TetGen prints with
/// printf even with -Q on some paths; callers hold gTetgenMutex, and our own code never prints
/// while this is active.
class StdoutSilencer {
  public:
    StdoutSilencer() {
        std::fflush(stdout);
        mSaved = ::dup(STDOUT_FILENO);
        const int devNull = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
        if (mSaved >= 0 && devNull >= 0) ::dup2(devNull, STDOUT_FILENO);
        if (devNull >= 0) ::close(devNull);
    }
    ~StdoutSilencer() {
        std::fflush(stdout);
        if (mSaved >= 0) {
            ::dup2(mSaved, STDOUT_FILENO);
            ::close(mSaved);
        }
    }
    StdoutSilencer(const StdoutSilencer&) = delete;
    StdoutSilencer& operator=(const StdoutSilencer&) = delete;

  private:
    int mSaved = -1;
};

/// Formats v in fixed notation with ~15 significant digits: TetGen's switch parser reads
/// digits and '.', and an 'e' could be taken for the next switch.
std::string fixedNumber(double v) {
    const int magnitude = v > 0 ? int(std::floor(std::log10(v))) : 0;
    const int decimals = std::clamp(15 - magnitude, 1, 340);
    std::string buf(400, '\0');
    const int n = std::snprintf(buf.data(), buf.size(), "%.*f", decimals, v);
    buf.resize(std::size_t(std::max(n, 0)));
    // Trailing zeros only lengthen the switch string.
    while (buf.size() > 2 && buf.back() == '0' && buf[buf.size() - 2] != '.') buf.pop_back();
    return buf;
}

/// Rejects point sets that TetGen would abort on (uncatchably) or cannot mesh.
void checkPoints(const std::vector<Vec3d>& points, const char* what) {
    if (points.size() < 4)
        fail<ValueError>(what, " has ", points.size(), " points; at least 4 are needed");
    if (points.size() > std::size_t(INT_MAX / 3))
        fail<ValueError>(what, " has ", points.size(), " points; TetGen takes at most ",
                         INT_MAX / 3);
    Bounds3d box;
    for (std::size_t i = 0; i < points.size(); ++i) {
        if (!isFinite(points[i]))
            fail<ValueError>(what, ": point ", i, " has a non-finite coordinate");
        box.extend(points[i]);
    }
    const Vec3d extent = box.diagonal();
    static const char* kAxis[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a)
        if (!(extent[a] > 0)) fail<ValueError>(what, " is flat: zero extent along ", kAxis[a]);

    // All points on one (slanted) plane: find a well-spread triangle, then any point off it.
    const Vec3d& p0 = points[0];
    std::size_t i1 = 0, i2 = 0;
    double best = 0;
    for (std::size_t i = 1; i < points.size(); ++i) {
        const Vec3d d = points[i] - p0;
        if (dot(d, d) > best) best = dot(d, d), i1 = i;
    }
    best = 0;
    for (std::size_t i = 1; i < points.size(); ++i) {
        const Vec3d c = cross(points[i1] - p0, points[i] - p0);
        if (dot(c, c) > best) best = dot(c, c), i2 = i;
    }
    // A relative tolerance, not an exact test: a nearly flat input is as hopeless for TetGen.
    const Vec3d n = cross(points[i1] - p0, points[i2] - p0);
    const double tol = 1e-12 * std::sqrt(dot(n, n)) * std::sqrt(dot(extent, extent));
    bool solid = false;
    if (best > 0)
        for (std::size_t i = 1; i < points.size() && !solid; ++i)
            solid = std::fabs(dot(points[i] - p0, n)) > tol;
    if (!solid) fail<ValueError>(what, " is flat: all points lie in one plane");
}

void checkSurface(const SurfaceMesh& surface) {
    checkPoints(surface.points, "the surface");
    const auto n = std::int64_t(surface.points.size());
    if (surface.triangles.empty()) fail<ValueError>("the surface has no triangles");
    if (surface.triangles.size() > std::size_t(INT_MAX))
        fail<ValueError>("the surface has too many triangles for TetGen: ",
                         surface.triangles.size());
    for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
        const Triangle& tri = surface.triangles[t];
        for (Index v : tri)
            if (v < 0 || v >= n)
                fail<ValueError>("triangle ", t, ": vertex index ", v, " out of range [0, ", n,
                                 ")");
        if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2])
            fail<ValueError>("triangle ", t, " is degenerate: it repeats a vertex (", tri[0], " ",
                             tri[1], " ", tri[2], ")");
        const Vec3d& a = surface.points[std::size_t(tri[0])];
        const Vec3d& b = surface.points[std::size_t(tri[1])];
        const Vec3d& c = surface.points[std::size_t(tri[2])];
        const Vec3d area2 = cross(b - a, c - a);
        const double edge2 = std::max({dot(b - a, b - a), dot(c - b, c - b), dot(a - c, a - c)});
        if (!(std::sqrt(dot(area2, area2)) > 1e-12 * edge2))
            fail<ValueError>("triangle ", t, " is degenerate: its corners are collinear");
    }
}

REAL* newPointList(const std::vector<Vec3d>& points) {
    auto* list = new REAL[points.size() * 3];
    for (std::size_t i = 0; i < points.size(); ++i) {
        list[3 * i + 0] = points[i].x;
        list[3 * i + 1] = points[i].y;
        list[3 * i + 2] = points[i].z;
    }
    return list;
}

/// Fills `in` with the surface as one triangle polygon per facet (new[] arrays, freed by
/// ~tetgenio).
void fillSurface(tetgenio& in, const SurfaceMesh& surface) {
    in.firstnumber = 0;
    in.numberofpoints = int(surface.points.size());
    in.pointlist = newPointList(surface.points);
    in.numberoffacets = int(surface.triangles.size());
    in.facetlist = new tetgenio::facet[surface.triangles.size()];
    for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
        tetgenio::facet& f = in.facetlist[t];
        tetgenio::init(&f);
        f.numberofpolygons = 1;
        f.polygonlist = new tetgenio::polygon[1];
        tetgenio::polygon& p = f.polygonlist[0];
        tetgenio::init(&p);
        p.numberofvertices = 3;
        p.vertexlist = new int[3];
        for (int k = 0; k < 3; ++k) p.vertexlist[k] = surface.triangles[t][std::size_t(k)];
    }
}

/// Runs TetGen with the error handling every call needs. Caller holds gTetgenMutex.
void runTetgen(const std::string& switches, tetgenio& in, tetgenio& out, tetgenio* addin,
               RefineContext* refine) {
    std::string sw = switches;  // TetGen takes a non-const char*.
    tRefineContext = refine;
    int code = 0;
    {
        StdoutSilencer silence;
        try {
            tetrahedralize(sw.data(), &in, &out, addin, nullptr);
        } catch (int e) {
            code = e;
        } catch (const std::bad_alloc&) {
            code = 1;
        }
    }
    tRefineContext = nullptr;
    if (refine != nullptr && refine->error) std::rethrow_exception(refine->error);
    if (code != 0) fail<ConversionError>("TetGen failed: ", tetgenErrorText(code));
}

/// Copies TetGen's output into a TetMesh with every tet positively oriented.
TetMesh toTetMesh(const tetgenio& out) {
    if (out.numberoftetrahedra <= 0 || out.numberofpoints <= 0 || out.tetrahedronlist == nullptr)
        fail<ConversionError>("TetGen produced no tetrahedra (the surface is probably not closed)");
    if (out.numberofcorners != 4)
        fail<ConversionError>("TetGen produced ", out.numberofcorners, "-node tets, expected 4");
    TetMesh mesh;
    mesh.points.resize(std::size_t(out.numberofpoints));
    for (std::size_t i = 0; i < mesh.points.size(); ++i)
        mesh.points[i] = {out.pointlist[3 * i], out.pointlist[3 * i + 1], out.pointlist[3 * i + 2]};
    mesh.tets.resize(std::size_t(out.numberoftetrahedra));
    std::int64_t positive = 0, negative = 0;
    for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
        Tet tet{out.tetrahedronlist[4 * t], out.tetrahedronlist[4 * t + 1],
                out.tetrahedronlist[4 * t + 2], out.tetrahedronlist[4 * t + 3]};
        for (Index v : tet)
            if (v < 0 || v >= out.numberofpoints)
                fail<ConversionError>("TetGen produced tet ", t, " with vertex ", v,
                                      " out of range");
        const auto& p = mesh.points;
        const double det = orient3dFast(p[std::size_t(tet[0])], p[std::size_t(tet[1])],
                                        p[std::size_t(tet[2])], p[std::size_t(tet[3])]);
        positive += det > 0;
        negative += det < 0;
        mesh.tets[t] = tet;
    }
    // TetGen orients all tets alike (with exact predicates); follow its convention as a whole
    // rather than trusting the rounded sign of each sliver.
    if (negative > positive)
        for (Tet& tet : mesh.tets) std::swap(tet[2], tet[3]);
    return mesh;
}

}  // namespace

TetMesh tetrahedralize(const SurfaceMesh& surface, const TetgenOptions& options) {
    checkSurface(surface);
    if (!(options.radiusEdgeRatio >= 0) || !std::isfinite(options.radiusEdgeRatio))
        fail<ValueError>("radius-edge ratio must be >= 0, got ", options.radiusEdgeRatio);
    if (options.radiusEdgeRatio > 0 && options.radiusEdgeRatio < 1)
        fail<ValueError>("radius-edge ratio ", options.radiusEdgeRatio,
                         " is below 1; TetGen's refinement does not terminate for such bounds");
    if (!(options.maxVolume >= 0) || !std::isfinite(options.maxVolume))
        fail<ValueError>("maximum tet volume must be >= 0, got ", options.maxVolume);
    for (std::size_t i = 0; i < options.extraPoints.size(); ++i)
        if (!isFinite(options.extraPoints[i]))
            fail<ValueError>("extra point ", i, " has a non-finite coordinate");

    std::string switches = "pQ";
    if (options.radiusEdgeRatio > 0) switches += "q" + fixedNumber(options.radiusEdgeRatio);
    if (options.maxVolume > 0) switches += "a" + fixedNumber(options.maxVolume);
    if (options.preserveSurface) switches += "Y";

    std::lock_guard<std::mutex> lock(gTetgenMutex);
    tetgenio in, out, addin;
    fillSurface(in, surface);
    RefineContext refine{&options.refine, nullptr};
    if (options.refine && options.radiusEdgeRatio > 0) in.tetunsuitable = tetUnsuitable;
    tetgenio* add = nullptr;
    if (!options.extraPoints.empty()) {
        switches += "i";
        addin.numberofpoints = int(options.extraPoints.size());
        addin.pointlist = newPointList(options.extraPoints);
        add = &addin;
    }
    runTetgen(switches, in, out, add, &refine);
    return toTetMesh(out);
}

TetMesh tetrahedralizePoints(const std::vector<Vec3d>& points) {
    checkPoints(points, "the point cloud");
    std::lock_guard<std::mutex> lock(gTetgenMutex);
    tetgenio in, out;
    in.firstnumber = 0;
    in.numberofpoints = int(points.size());
    in.pointlist = newPointList(points);
    runTetgen("Q", in, out, nullptr, nullptr);
    return toTetMesh(out);
}

std::vector<Index> findSelfIntersections(const SurfaceMesh& surface) {
    checkSurface(surface);
    std::lock_guard<std::mutex> lock(gTetgenMutex);
    tetgenio in, out;
    fillSurface(in, surface);
    runTetgen("pdQ", in, out, nullptr, nullptr);
    if (out.numberoftrifaces <= 0 || out.trifacelist == nullptr) return {};

    // TetGen may renumber points (it drops duplicates), so map its faces back by position.
    std::map<std::array<double, 3>, Index> pointIds;
    for (std::size_t i = 0; i < surface.points.size(); ++i) {
        const Vec3d& p = surface.points[i];
        pointIds.emplace(std::array<double, 3>{p.x, p.y, p.z}, Index(i));
    }
    std::map<std::array<Index, 3>, Index> faceIds;
    for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
        Triangle key = surface.triangles[t];
        std::sort(key.begin(), key.end());
        faceIds.emplace(key, Index(t));
    }
    std::vector<Index> faces;
    for (int f = 0; f < out.numberoftrifaces; ++f) {
        std::array<Index, 3> key{};
        bool known = true;
        for (int k = 0; k < 3 && known; ++k) {
            const int v = out.trifacelist[3 * f + k];
            if (v < 0 || v >= out.numberofpoints) {
                known = false;
                break;
            }
            const REAL* q = &out.pointlist[3 * v];
            auto it = pointIds.find({q[0], q[1], q[2]});
            known = it != pointIds.end();
            if (known) key[std::size_t(k)] = it->second;
        }
        if (!known) continue;
        std::sort(key.begin(), key.end());
        auto it = faceIds.find(key);
        if (it != faceIds.end()) faces.push_back(it->second);
    }
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
    return faces;
}

}  // namespace tetcast
