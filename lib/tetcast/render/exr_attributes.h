#pragma once
/// @file exr_attributes.h
/// @brief The header attributes of a rendered frame's EXR, the same from the tool, the
/// benchmarks and the Python module: what was rendered (camera, field), how (method,
/// integrator, instruction-set level), in how long, by which version.
#include <map>
#include <string>

#include <tetcast/render/camera.h>
#include <tetcast/render/renderer.h>

namespace tetcast {

/// "tetcast:camera", "tetcast:method", "tetcast:integrator", "tetcast:isa", "tetcast:field",
/// "tetcast:renderSeconds" (setup + cast), "tetcast:version" and "software", for writeExr.
/// Method, integrator and level come from the stats (what ran), the rest from the settings.
std::map<std::string, std::string> exrAttributes(const RenderSettings& settings,
                                                 const RenderStats& stats);

/// The camera as the EXR header gives it, every number to 17 digits (so it reads back exactly):
/// "eye x y z; target x y z; up x y z; fov_y F" (or "ortho_height H").
std::string cameraText(const Camera& camera);

}  // namespace tetcast
