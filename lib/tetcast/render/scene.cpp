#include <tetcast/render/scene.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <set>

#include <nlohmann/json.hpp>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/render/scene_limits.h>
#include <tetcast/render/detail/strict_json.h>

namespace tetcast {

using nlohmann::json;

namespace {

// Reads the keys of one JSON object, rejecting unknown ones, with the path in every message.
class ObjectReader {
  public:
    ObjectReader(const json& j, std::string where, const std::string& source)
        : mJ(j), mWhere(std::move(where)), mSource(source) {
        if (!j.is_object()) error("must be an object");
    }
    [[noreturn]] void error(const std::string& what) const {
        fail<ValueError>(mSource, ": ", mWhere.empty() ? "scene" : mWhere, ": ", what);
    }
    const json* get(const std::string& key) {
        mSeen.insert(key);
        auto it = mJ.find(key);
        return it == mJ.end() ? nullptr : &*it;
    }
    std::string path(const std::string& key) const {
        return mWhere.empty() ? key : mWhere + "." + key;
    }
    double number(const std::string& key, double def) {
        const json* v = get(key);
        if (!v) return def;
        if (!v->is_number()) fail<ValueError>(mSource, ": ", path(key), ": must be a number");
        const double d = v->get<double>();
        if (!std::isfinite(d)) fail<ValueError>(mSource, ": ", path(key), ": must be finite");
        return d;
    }
    int integer(const std::string& key, int def, int lo = std::numeric_limits<int>::min(),
                int hi = std::numeric_limits<int>::max()) {
        const json* v = get(key);
        if (!v) return def;
        return int(strictJsonInteger(*v, lo, hi, mSource, path(key)));
    }
    bool boolean(const std::string& key, bool def) {
        const json* v = get(key);
        if (!v) return def;
        if (!v->is_boolean()) fail<ValueError>(mSource, ": ", path(key), ": must be true or false");
        return v->get<bool>();
    }
    std::string string(const std::string& key, const std::string& def, bool required = false) {
        const json* v = get(key);
        if (!v) {
            if (required) fail<ValueError>(mSource, ": missing key '", path(key), "'");
            return def;
        }
        if (!v->is_string()) fail<ValueError>(mSource, ": ", path(key), ": must be a string");
        return v->get<std::string>();
    }
    Vec3d vec3(const std::string& key, const Vec3d& def, bool required = false) {
        const json* v = get(key);
        if (!v) {
            if (required) fail<ValueError>(mSource, ": missing key '", path(key), "'");
            return def;
        }
        if (!v->is_array() || v->size() != 3)
            fail<ValueError>(mSource, ": ", path(key), ": must be an array of 3 numbers");
        Vec3d r;
        for (int k = 0; k < 3; ++k) {
            if (!(*v)[k].is_number())
                fail<ValueError>(mSource, ": ", path(key), ": must be an array of 3 numbers");
            r[k] = (*v)[k].get<double>();
            if (!std::isfinite(r[k]))
                fail<ValueError>(mSource, ": ", path(key), ": must be finite");
        }
        return r;
    }
    // Call last: every key of the object must have been asked for.
    void finish() const {
        for (auto it = mJ.begin(); it != mJ.end(); ++it)
            if (!mSeen.count(it.key()))
                fail<ValueError>(mSource, ": unknown key '", path(it.key()), "'");
    }

  private:
    const json& mJ;
    std::string mWhere;
    const std::string& mSource;
    std::set<std::string> mSeen;
};

Camera parseCamera(const json& j, const std::string& where, const std::string& source) {
    ObjectReader o(j, where, source);
    Camera c;
    c.eye = o.vec3("eye", c.eye, true);
    c.target = o.vec3("target", c.target, true);
    c.up = o.vec3("up", c.up);
    const bool hasFov = j.contains("fov_y"), hasOrtho = j.contains("ortho_height");
    if (hasFov && hasOrtho) o.error("give either fov_y or ortho_height, not both");
    c.fovY = o.number("fov_y", c.fovY);
    c.orthoHeight = o.number("ortho_height", c.orthoHeight);
    c.orthographic = hasOrtho;
    o.finish();
    checkCamera(c, source, where);
    return c;
}

TransferFunction parseTf(const json& j, const std::string& source) {
    ObjectReader o(j, "transfer_function", source);
    const json* pts = o.get("points");
    if (!pts) o.error("missing key 'points'");
    o.finish();
    if (!pts->is_array() || pts->empty()) o.error("points: must be a non-empty array");
    std::vector<double> values;
    std::vector<TfSample> samples;
    for (std::size_t k = 0; k < pts->size(); ++k) {
        const json& p = (*pts)[k];
        if (!p.is_array() || p.size() != 5)
            fail<ValueError>(source, ": transfer_function.points[", k,
                             "]: must be [value, r, g, b, sigma]");
        double d[5];
        for (int i = 0; i < 5; ++i) {
            if (!p[i].is_number())
                fail<ValueError>(source, ": transfer_function.points[", k, "]: must be numbers");
            d[i] = p[i].get<double>();
        }
        values.push_back(d[0]);
        samples.push_back({d[1], d[2], d[3], d[4]});
    }
    try {
        return TransferFunction(std::move(values), std::move(samples));
    } catch (const ValueError& e) {
        std::string what = e.what();
        const std::string prefix = "transfer function: ";
        if (what.rfind(prefix, 0) == 0) what = what.substr(prefix.size());
        fail<ValueError>(source, ": transfer_function.points: ", what);
    }
}

RenderOptions parseRender(const json& j, const std::string& source) {
    ObjectReader o(j, "render", source);
    RenderOptions r;
    if (const json* m = o.get("method")) {
        if (!m->is_string()) o.error("method: must be a string");
        try {
            r.method = parseMethod(m->get<std::string>());
        } catch (const ValueError& e) {
            o.error(e.what());
        }
    }
    r.slots = o.integer("slots", r.slots);
    r.ways = o.integer("ways", r.ways);
    r.exitHints = o.boolean("exit_hints", r.exitHints);
    r.tile = o.integer("tile", r.tile);
    r.threads = o.integer("threads", r.threads);
    if (const json* i = o.get("integrator")) {
        if (!i->is_string()) o.error("integrator: must be a string");
        try {
            r.integrator = IntegratorSpec::parse(i->get<std::string>());
        } catch (const ValueError& e) {
            o.error(e.what());
        }
    }
    r.aovDepth = o.boolean("aov_depth", r.aovDepth);
    r.depthThreshold = o.number("depth_threshold", r.depthThreshold);
    r.aovCrossings = o.boolean("aov_crossings", r.aovCrossings);
    o.finish();
    return r;
}

Orbit parseOrbit(const json& j, const std::string& source) {
    ObjectReader o(j, "frames.orbit", source);
    Orbit orb;
    orb.center = o.vec3("center", orb.center, true);
    orb.radius = o.number("radius", orb.radius);
    orb.count = o.integer("count", orb.count, 1, kMaxSceneFrames);
    orb.up = o.vec3("up", orb.up);
    orb.elevationDeg = o.number("elevation_deg", orb.elevationDeg);
    orb.fovY = o.number("fov_y", orb.fovY);
    o.finish();
    if (orb.count < 1) o.error("count must be >= 1");
    if (!(orb.radius > 0)) o.error("radius must be > 0");
    if (length(orb.up) == 0) o.error("up must not be zero");
    if (!(orb.radius <= kMaxSceneCoordinate))
        o.error("radius must be at most " + std::to_string(kMaxSceneCoordinate));
    checkCamera(orb.camera(0), source, "frames.orbit");
    return orb;
}

}  // namespace

Camera Orbit::camera(int k) const {
    const Vec3d w = normalize(up);
    Vec3d ref = std::fabs(w.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
    const Vec3d x = normalize(ref - w * dot(ref, w));
    const Vec3d y = cross(w, x);
    const double az = 2.0 * M_PI * double(k) / double(count);
    const double el = elevationDeg * M_PI / 180.0;
    const Vec3d dir = (x * std::cos(az) + y * std::sin(az)) * std::cos(el) + w * std::sin(el);
    Camera c;
    c.eye = center + dir * radius;
    c.target = center;
    c.up = w;
    c.fovY = fovY;
    return c;
}

int Scene::frameCount() const {
    if (orbit) return orbit->count;
    if (!frames.empty()) return int(frames.size());
    return 1;
}

Camera Scene::frameCamera(int k) const {
    if (orbit) return orbit->camera(k);
    if (!frames.empty()) return frames.at(std::size_t(k));
    if (!camera) fail<ValueError>(sourcePath, ": missing key 'camera'");
    return *camera;
}

bool hasFramePattern(const std::string& pattern) {
    return pattern.find('#') != std::string::npos;
}

std::string applyFramePattern(const std::string& pattern, int frame) {
    std::string out;
    for (std::size_t i = 0; i < pattern.size();) {
        if (pattern[i] != '#') {
            out += pattern[i++];
            continue;
        }
        std::size_t n = 0;
        while (i + n < pattern.size() && pattern[i + n] == '#') ++n;
        // In 64 bits: -INT_MIN does not fit an int.
        std::string num = std::to_string(std::llabs(static_cast<long long>(frame)));
        if (num.size() < n) num.insert(0, n - num.size(), '0');
        if (frame < 0) num.insert(0, "-");
        out += num;
        i += n;
    }
    return out;
}

std::string Scene::meshPath(int frame) const {
    const std::string m = applyFramePattern(mesh, frame);
    std::filesystem::path p(m);
    if (p.is_absolute() || baseDir.empty()) return m;
    return (std::filesystem::path(baseDir) / p).string();
}

void Scene::validate() const {
    const std::string& s = sourcePath.empty() ? std::string("scene") : sourcePath;
    if (width < 1 || height < 1 || width > kMaxImageEdge || height > kMaxImageEdge)
        fail<ValueError>(s, ": image: ", width, "x", height,
                         " is empty or too large (width and height must be in 1..", kMaxImageEdge,
                         ")");
    if (std::int64_t(width) * height > (std::int64_t(1) << 28))
        fail<ValueError>(s, ": image: ", width, "x", height, " is too large");
    if (render.slots < 1 || render.slots > 1024)
        fail<ValueError>(s, ": render.slots: ", render.slots, " is outside 1..1024");
    if (render.ways < 1 || render.ways > 64)
        fail<ValueError>(s, ": render.ways: ", render.ways, " is outside 1..64");
    if (render.tile < 0 || render.tile > 256)
        fail<ValueError>(s, ": render.tile: ", render.tile, " is outside 0..256 (0: auto)");
    if (render.threads < 0) fail<ValueError>(s, ": render.threads must be >= 0");
    if (frameCount() > kMaxSceneFrames)
        fail<ValueError>(s, ": ", frameCount(), " frames, more than ", kMaxSceneFrames);
    if (firstFrame < -kMaxFirstFrame || firstFrame > kMaxFirstFrame)
        fail<ValueError>(s, ": first_frame: ", firstFrame, " is outside ", -kMaxFirstFrame, "..",
                         kMaxFirstFrame);
    if (camera) checkCamera(*camera, s, "camera");
    if (!(termination >= 0 && termination < 1))
        fail<ValueError>(s, ": termination must be in [0, 1), got ", termination);
    if (!(render.depthThreshold > 0 && render.depthThreshold <= 1))
        fail<ValueError>(s, ": render.depth_threshold must be in (0, 1]");
    if (transferFunction.size() == 0) fail<ValueError>(s, ": missing key 'transfer_function'");
    if (mesh.empty()) fail<ValueError>(s, ": missing key 'mesh'");
    if (field.empty()) fail<ValueError>(s, ": missing key 'field'");
    if (!camera && frames.empty() && !orbit) fail<ValueError>(s, ": missing key 'camera'");
}

Scene parseScene(const std::string& jsonText, const std::string& sourceName,
                 const std::string& baseDir) {
    const json j = parseStrictJson(jsonText, sourceName);
    Scene s;
    s.sourcePath = sourceName;
    s.baseDir = baseDir;
    ObjectReader o(j, "", sourceName);
    s.mesh = o.string("mesh", "", true);
    s.field = o.string("field", "", true);
    if (const json* c = o.get("camera")) s.camera = parseCamera(*c, "camera", sourceName);
    if (const json* im = o.get("image")) {
        ObjectReader io(*im, "image", sourceName);
        s.width = io.integer("width", s.width);
        s.height = io.integer("height", s.height);
        io.finish();
    }
    const json* tf = o.get("transfer_function");
    if (!tf) fail<ValueError>(sourceName, ": missing key 'transfer_function'");
    s.transferFunction = parseTf(*tf, sourceName);
    s.termination = o.number("termination", 0.0);
    if (const json* r = o.get("render")) s.render = parseRender(*r, sourceName);
    if (const json* fr = o.get("frames")) {
        if (fr->is_array()) {
            if (fr->empty()) fail<ValueError>(sourceName, ": frames: must not be empty");
            for (std::size_t k = 0; k < fr->size(); ++k)
                s.frames.push_back(
                    parseCamera((*fr)[k], "frames[" + std::to_string(k) + "]", sourceName));
        } else if (fr->is_object()) {
            ObjectReader fo(*fr, "frames", sourceName);
            const json* orb = fo.get("orbit");
            fo.finish();
            if (!orb)
                fail<ValueError>(sourceName,
                                 ": frames: expected a list of cameras or {\"orbit\": {...}}");
            s.orbit = parseOrbit(*orb, sourceName);
        } else {
            fail<ValueError>(sourceName,
                             ": frames: expected a list of cameras or {\"orbit\": {...}}");
        }
    }
    s.firstFrame = o.integer("first_frame", 1, -kMaxFirstFrame, kMaxFirstFrame);
    o.finish();
    s.validate();
    return s;
}

Scene loadScene(const std::string& path) {
    const std::string text = readFileBytes(path);
    const std::string base = std::filesystem::path(path).parent_path().string();
    return parseScene(text, path, base);
}

}  // namespace tetcast
