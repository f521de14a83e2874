#include <support/real_surfaces.h>

#include <map>
#include <memory>
#include <mutex>

#include <tetcast/import/surface_reader.h>

namespace tetcast::test {

const SurfaceMesh& realSurface(const std::string& name) {
    static std::mutex mutex;
    static std::map<std::string, std::unique_ptr<const SurfaceMesh>> cache;
    const std::lock_guard<std::mutex> lock(mutex);
    std::unique_ptr<const SurfaceMesh>& slot = cache[name];
    if (!slot) slot = std::make_unique<const SurfaceMesh>(readSurface(realMeshPath(name)));
    return *slot;
}

}  // namespace tetcast::test
