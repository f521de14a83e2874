#include <tetcast/render/exr_attributes.h>

#include <sstream>

#include <tetcast/core/version.h>

namespace tetcast {

std::string cameraText(const Camera& c) {
    std::ostringstream os;
    os.precision(17);
    os << "eye " << c.eye.x << " " << c.eye.y << " " << c.eye.z << "; target " << c.target.x << " "
       << c.target.y << " " << c.target.z << "; up " << c.up.x << " " << c.up.y << " " << c.up.z
       << "; " << (c.orthographic ? "ortho_height " : "fov_y ")
       << (c.orthographic ? c.orthoHeight : c.fovY);
    return os.str();
}

std::map<std::string, std::string> exrAttributes(const RenderSettings& settings,
                                                 const RenderStats& stats) {
    std::ostringstream secs;
    secs << stats.setupSeconds + stats.castSeconds;
    return {{"tetcast:camera", cameraText(settings.camera)},
            {"tetcast:method", stats.method},
            {"tetcast:integrator", stats.integrator},
            {"tetcast:isa", stats.isa},
            {"tetcast:field", settings.field},
            {"tetcast:renderSeconds", secs.str()},
            {"tetcast:version", kVersion},
            {"software", std::string("tetcast ") + kVersion}};
}

}  // namespace tetcast
