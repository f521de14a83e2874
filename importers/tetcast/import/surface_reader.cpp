#include <tetcast/import/surface_reader.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <fstream>
#include <istream>
#include <limits>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

// MeshIO.hh must come before the mesh kernel headers (OpenMesh registers its readers there).
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/import/surface_header_check.h>

namespace tetcast {
namespace {

struct DoubleTraits : OpenMesh::DefaultTraits {
    using Point = OpenMesh::Vec3d;
    using Normal = OpenMesh::Vec3d;
};
using OmMesh = OpenMesh::TriMesh_ArrayKernelT<DoubleTraits>;

/// OpenMesh's importer, also recording every vertex and face exactly as the reader passes
/// them: OpenMesh's own mesh drops or re-wires faces it cannot hold, we want them all.
class RecordingImporter : public OpenMesh::IO::ImporterT<OmMesh> {
  public:
    explicit RecordingImporter(OmMesh& mesh) : ImporterT(mesh), mMesh(mesh) {}

    OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3f& p) override {
        return record(ImporterT::add_vertex(p));
    }
    OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3d& p) override {
        return record(ImporterT::add_vertex(p));
    }
    OpenMesh::VertexHandle add_vertex() override { return record(ImporterT::add_vertex()); }
    OpenMesh::FaceHandle add_face(const OpenMesh::IO::BaseImporter::VHandles& indices) override {
        std::vector<int> face;
        face.reserve(indices.size());
        for (const auto& vh : indices) face.push_back(vh.idx());
        mFaces.push_back(std::move(face));
        return ImporterT::add_face(indices);
    }

    /// The recorded vertices (in file order) and faces (as indices into them).
    SurfaceMesh take(const std::string& path) {
        std::vector<Index> mine(mMesh.n_vertices(), kNoIndex);
        SurfaceMesh s;
        s.points.reserve(mVertices.size());
        for (std::size_t i = 0; i < mVertices.size(); ++i) {
            const auto& p = mMesh.point(OmMesh::VertexHandle(mVertices[i]));
            s.points.push_back({p[0], p[1], p[2]});
            mine[std::size_t(mVertices[i])] = Index(i);
        }
        for (std::size_t f = 0; f < mFaces.size(); ++f) {
            const auto& face = mFaces[f];
            if (face.size() < 3)
                fail<IoError>(path, ": face ", f, " has ", face.size(), " vertices, need 3");
            std::vector<Index> ids;
            for (int h : face) {
                if (h < 0 || std::size_t(h) >= mine.size() || mine[std::size_t(h)] == kNoIndex)
                    fail<IoError>(path, ": face ", f, " refers to a vertex that does not exist");
                ids.push_back(mine[std::size_t(h)]);
            }
            // A fan, as OpenMesh's TriMesh triangulates.
            for (std::size_t k = 1; k + 1 < ids.size(); ++k)
                s.triangles.push_back({ids[0], ids[k], ids[k + 1]});
        }
        return s;
    }

  private:
    OpenMesh::VertexHandle record(OpenMesh::VertexHandle vh) {
        if (vh.is_valid()) mVertices.push_back(vh.idx());
        return vh;
    }
    OmMesh& mMesh;
    std::vector<int> mVertices;
    std::vector<std::vector<int>> mFaces;
};

/// Silences OpenMesh's log and error streams for the lifetime of the object (the reader
/// reports to them; we report through exceptions).
class OpenMeshQuiet {
  public:
    OpenMeshQuiet()
        : mLog(::omlog().is_enabled()), mOut(::omout().is_enabled()), mErr(::omerr().is_enabled()) {
        ::omlog().disable();
        ::omout().disable();
        ::omerr().disable();
    }
    ~OpenMeshQuiet() {
        if (mLog) ::omlog().enable();
        if (mOut) ::omout().enable();
        if (mErr) ::omerr().enable();
    }
    OpenMeshQuiet(const OpenMeshQuiet&) = delete;
    OpenMeshQuiet& operator=(const OpenMeshQuiet&) = delete;

  private:
    bool mLog, mOut, mErr;
};

std::string lowerExtension(const std::string& path) {
    const auto dot = path.find_last_of('.');
    const auto slash = path.find_last_of('/');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
    std::string ext = path.substr(dot + 1);
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

}  // namespace

SurfaceMesh readSurface(const std::string& path) {
    const std::string ext = lowerExtension(path);
    if (ext != "off" && ext != "obj" && ext != "ply" && ext != "stl")
        fail<IoError>(path, ": unknown surface format '", ext.empty() ? "" : "." + ext,
                      "' (expected .off, .obj, .ply or .stl)");
    {
        std::ifstream probe(path, std::ios::binary);
        if (!probe) fail<IoError>(path, ": cannot open the file (missing or unreadable)");
        checkRegularInputFile(path);
        if (probe.peek() == std::ifstream::traits_type::eof())
            fail<IoError>(path, ": the file is empty");
    }
    std::string offText;
    if (ext == "off" || ext == "ply" || ext == "obj") {
        const std::string bytes = readFileBytes(path);
        if (ext == "off")
            offText = checkedOffText(path, bytes);
        else
            checkSurfaceHeader(path, ext, bytes);
    }
    OmMesh mesh;
    RecordingImporter importer(mesh);
    bool ok = false;
    {
        // OpenMesh's IOManager and its log switches are process-wide.
        static std::mutex readMutex;
        std::lock_guard<std::mutex> lock(readMutex);
        OpenMeshQuiet quiet;
        OpenMesh::IO::Options opt;
        try {
            if (ext == "off") {
                // What the check read (checkedOffText), not the file: the two parse alike.
                std::istringstream in(offText, std::ios::in | std::ios::binary);
                ok = OpenMesh::IO::IOManager().read(in, ".off", importer, opt);
            } else {
                ok = OpenMesh::IO::IOManager().read(path, importer, opt);
            }
        } catch (const std::exception& e) {
            fail<IoError>(path, ": cannot parse the surface (", e.what(), ")");
        }
    }
    if (!ok) fail<IoError>(path, ": cannot parse the surface (malformed ", ext, " file)");
    SurfaceMesh s = importer.take(path);
    if (s.triangles.empty()) fail<IoError>(path, ": the file holds no faces");
    return s;
}

}  // namespace tetcast
