/// @file make_seeds.cpp
/// @brief fuzz_make_seeds OUTDIR [HARNESS...]: writes each harness's seed corpus,
/// OUTDIR/<harness>/*, with tetcast's own writers (the ones `tetcast` uses: .vtu, .vtk,
/// .node/.ele, example-vdb, EXR) and, for the surface formats tetcast only reads, small
/// writers here: a cube and an icosphere in every variant the readers take. Small files, so
/// that libFuzzer's -max_len (fuzz/CMakeLists.txt) covers them. Deterministic: the same
/// bytes on every run (the EXR writer stores no time; the VDB's UUID is fixed here).
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/import/surface_shapes.h>
#include <tetcast/import/vdb_example.h>
#include <tetcast/io/tetgen_files_io.h>
#include <tetcast/io/vtk_legacy_io.h>
#include <tetcast/io/vtu_io.h>
#include <tetcast/render/exr_io.h>
#include <tetcast/tet/generators.h>

#include "exr_seed_size.h"
#include "tetgen_separator.h"

namespace fs = std::filesystem;
using namespace tetcast;

namespace {

void put(const fs::path& file, const std::string& bytes) {
    std::FILE* fp = std::fopen(file.c_str(), "wb");
    if (!fp || std::fwrite(bytes.data(), 1, bytes.size(), fp) != bytes.size() ||
        std::fclose(fp) != 0)
        fail<IoError>(file.string(), ": cannot write");
}

/// The meshes of the mesh seeds: a tet, a cube in 5 and a 2x1x1 box in 6, with point and
/// cell fields (one a 3-vector).
std::vector<std::pair<std::string, TetMesh>> seedMeshes() {
    TetMesh tet = makeSingleTet();
    addPointField(tet, "f", [](const Vec3d& p) { return p.x + 2 * p.y; });
    TetMesh cube = makeBoxGrid(1, 1, 1, {0, 0, 0}, {1, 1, 1}, CubeSplit::Five);
    addPointField(cube, "density", [](const Vec3d& p) { return p.x * p.y + p.z; });
    addCellField(cube, "region", [](const Vec3d& c) { return c.x > 0.5 ? 1.0 : 0.0; });
    TetMesh box = makeBoxGrid(2, 1, 1, {-1, 0, 0}, {1, 1, 1}, CubeSplit::Six);
    std::vector<double> v;
    for (const Vec3d& p : box.points) v.insert(v.end(), {p.x, p.y, p.z});
    box.addField("velocity", FieldAssociation::Point, v, 3);
    return {{"tet", tet}, {"cube5", cube}, {"box6", box}};
}

void vtuSeeds(const fs::path& d) {
    for (const auto& [name, mesh] : seedMeshes()) {
        MeshWriteOptions o;
        o.vtuEncoding = VtuEncoding::Ascii;
        put(d / (name + "_ascii.vtu"), vtuBytes(mesh, o));
        for (bool z : {false, true}) {
            o.compress = z;
            o.vtuEncoding = VtuEncoding::Binary;
            put(d / (name + "_base64" + (z ? "_zlib" : "") + ".vtu"), vtuBytes(mesh, o));
            o.vtuEncoding = VtuEncoding::Appended;
            o.float64Fields = !z;
            put(d / (name + "_appended" + (z ? "_zlib_f32" : "") + ".vtu"), vtuBytes(mesh, o));
        }
    }
    // A hexahedron (VTK type 12), split into tets by the reader, UInt32 headers, Int32 ids.
    put(d / "hex_ascii.vtu", R"(<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt32">
 <UnstructuredGrid><Piece NumberOfPoints="8" NumberOfCells="1">
  <Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">
   0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1</DataArray></Points>
  <Cells>
   <DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 3 4 5 6 7</DataArray>
   <DataArray type="Int32" Name="offsets" format="ascii">8</DataArray>
   <DataArray type="UInt8" Name="types" format="ascii">12</DataArray>
  </Cells>
  <PointData Scalars="s"><DataArray type="Float64" Name="s" format="ascii">0 1 2 3 4 5 6 7</DataArray></PointData>
  <CellData><DataArray type="Int32" Name="id" format="ascii">7</DataArray></CellData>
 </Piece></UnstructuredGrid>
</VTKFile>
)");
    put(d / "image.vti", R"(<?xml version="1.0"?>
<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" header_type="UInt64">
 <ImageData WholeExtent="0 2 0 1 0 1" Origin="0 0 0" Spacing="1 1 1">
  <Piece Extent="0 2 0 1 0 1">
   <PointData><DataArray type="Float32" Name="t" format="ascii">0 1 2 3 4 5 6 7 8 9 10 11</DataArray></PointData>
  </Piece></ImageData>
</VTKFile>
)");
}

void vtkSeeds(const fs::path& d) {
    for (const auto& [name, mesh] : seedMeshes()) {
        MeshWriteOptions o;
        for (bool bin : {false, true}) {
            o.legacyBinary = bin;
            o.float64Fields = !bin;
            put(d / (name + (bin ? "_binary.vtk" : "_ascii.vtk")), vtkLegacyBytes(mesh, o));
        }
    }
    // VTK 5.1's OFFSETS/CONNECTIVITY form, a hexahedron, and the other attribute kinds.
    put(d / "hex_v51.vtk", R"(# vtk DataFile Version 5.1
hex
ASCII
DATASET UNSTRUCTURED_GRID
POINTS 8 float
0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1
CELLS 2 8
OFFSETS vtktypeint64
0 8
CONNECTIVITY vtktypeint64
0 1 2 3 4 5 6 7
CELL_TYPES 1
12
POINT_DATA 8
SCALARS s double 1
LOOKUP_TABLE default
0 1 2 3 4 5 6 7
VECTORS v float
0 0 1 0 1 0 1 0 0 1 1 1 0 0 1 0 1 0 1 0 0 1 1 1
CELL_DATA 1
FIELD extra 1
id 1 1 int
7
)");
}

void tetgenSeeds(const fs::path& d) {
    for (const auto& [name, mesh] : seedMeshes()) {
        const auto [node, ele] = tetGenTexts(mesh);
        put(d / (name + ".nodeele"), node + std::string(fuzz::kTetGenSeparator) + ele);
    }
    // 0-based, with a boundary marker, a 10-node tet and a region attribute; comments.
    put(d / "ten_node.nodeele", std::string("# points\n10 3 0 1\n") +
                                    "0 0 0 0 1\n1 1 0 0 1\n2 0 1 0 1\n3 0 0 1 0\n"
                                    "4 0.5 0 0 0\n5 0.5 0.5 0 0\n6 0 0.5 0 0\n"
                                    "7 0 0 0.5 0\n8 0.5 0 0.5 0\n9 0 0.5 0.5 0\n" +
                                    std::string(fuzz::kTetGenSeparator) +
                                    "1 10 1\n0 0 1 2 3 4 5 6 7 8 9 2.5 # a tet\n");
}

struct Shape {
    std::string name;
    SurfaceMesh surface;
};

std::vector<Shape> seedShapes() {
    return {{"cube", makeCubeSurface({0, 0, 0}, {1, 1, 1})},
            {"sphere", makeIcosphere({0, 0, 0}, 1.0, 1)}};
}

std::string number(double x) {
    std::ostringstream os;
    os.precision(9);
    os << x;
    return os.str();
}

void offSeeds(const fs::path& d) {
    for (const Shape& s : seedShapes()) {
        std::ostringstream os;
        os << "OFF\n# " << s.name << "\n"
           << s.surface.points.size() << " " << s.surface.triangles.size() << " 0\n";
        for (const Vec3d& p : s.surface.points)
            os << number(p.x) << " " << number(p.y) << " " << number(p.z) << "\n";
        for (const Triangle& t : s.surface.triangles)
            os << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
        put(d / (s.name + ".off"), os.str());
    }
    // Colours and normals per vertex, quads (fanned into triangles).
    put(d / "cube_cnoff.off",
        "CNOFF\n8 6 12\n"
        "0 0 0 0 0 -1 1 0 0 1\n1 0 0 0 0 -1 0 1 0 1\n1 1 0 0 0 -1 0 0 1 1\n"
        "0 1 0 0 0 -1 1 1 0 1\n0 0 1 0 0 1 1 0 1 1\n1 0 1 0 0 1 0 1 1 1\n"
        "1 1 1 0 0 1 1 1 1 1\n0 1 1 0 0 1 0 0 0 1\n"
        "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n");
}

void plyHeader(std::ostringstream& os, const std::string& format, const Shape& s, bool dbl) {
    os << "ply\nformat " << format << " 1.0\ncomment " << s.name << "\n"
       << "element vertex " << s.surface.points.size() << "\n";
    for (const char* c : {"x", "y", "z"})
        os << "property " << (dbl ? "double " : "float ") << c << "\n";
    os << "element face " << s.surface.triangles.size() << "\n"
       << "property list uchar int vertex_indices\nend_header\n";
}

template <typename T>
void putBinary(std::string& out, T v, bool big) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big)
        for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    out.append(b, sizeof(T));
}

void plySeeds(const fs::path& d) {
    for (const Shape& s : seedShapes()) {
        std::ostringstream a;
        plyHeader(a, "ascii", s, false);
        for (const Vec3d& p : s.surface.points)
            a << number(p.x) << " " << number(p.y) << " " << number(p.z) << "\n";
        for (const Triangle& t : s.surface.triangles)
            a << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
        put(d / (s.name + "_ascii.ply"), a.str());
        for (bool big : {false, true}) {
            std::ostringstream h;
            plyHeader(h, big ? "binary_big_endian" : "binary_little_endian", s, big);
            std::string body;
            for (const Vec3d& p : s.surface.points)
                for (double c : {p.x, p.y, p.z}) {
                    if (big)
                        putBinary(body, c, true);
                    else
                        putBinary(body, float(c), false);
                }
            for (const Triangle& t : s.surface.triangles) {
                body.push_back(char(3));
                for (Index v : t) putBinary(body, std::int32_t(v), big);
            }
            put(d / (s.name + (big ? "_be.ply" : "_le.ply")), h.str() + body);
        }
    }
    // An extra element and per-vertex properties the reader skips.
    put(d / "cube_extra.ply",
        "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
        "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
        "element face 6\nproperty list uchar int vertex_indices\nelement edge 1\n"
        "property int vertex1\nproperty int vertex2\nend_header\n"
        "0 0 0 255 0 0\n1 0 0 0 255 0\n1 1 0 0 0 255\n0 1 0 9 9 9\n"
        "0 0 1 1 2 3\n1 0 1 4 5 6\n1 1 1 7 8 9\n0 1 1 0 0 0\n"
        "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n0 1\n");
}

void objSeeds(const fs::path& d) {
    for (const Shape& s : seedShapes()) {
        std::ostringstream os;
        os << "# " << s.name << "\no " << s.name << "\n";
        for (const Vec3d& p : s.surface.points)
            os << "v " << number(p.x) << " " << number(p.y) << " " << number(p.z) << "\n";
        for (const Triangle& t : s.surface.triangles)
            os << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
        put(d / (s.name + ".obj"), os.str());
    }
    // Texture coordinates, normals, negative (relative) indices, quads, groups.
    put(d / "cube_vtn.obj",
        "mtllib none.mtl\ng cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
        "v 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n"
        "usemtl m\ns off\nf 1/1/1 4/2/1 3/3/1 2/1/1\nf 5//1 6//1 7//1 8//1\n"
        "f 1/1 2/2 6/3 5/1\nf -7 -6 -2 -3\nf 3 4 8 7\nf 4 1 5 8\n");
}

void stlSeeds(const fs::path& d) {
    for (const Shape& s : seedShapes()) {
        std::ostringstream a;
        a << "solid " << s.name << "\n";
        std::string bin(80, '\0');
        std::memcpy(bin.data(), "tetcast fuzz seed", 17);
        putBinary(bin, std::uint32_t(s.surface.triangles.size()), false);
        for (const Triangle& t : s.surface.triangles) {
            const Vec3d& p0 = s.surface.points[std::size_t(t[0])];
            const Vec3d& p1 = s.surface.points[std::size_t(t[1])];
            const Vec3d& p2 = s.surface.points[std::size_t(t[2])];
            const Vec3d n = normalize(cross(p1 - p0, p2 - p0));
            a << " facet normal " << number(n.x) << " " << number(n.y) << " " << number(n.z)
              << "\n  outer loop\n";
            for (const Vec3d* p : {&p0, &p1, &p2})
                a << "   vertex " << number(p->x) << " " << number(p->y) << " " << number(p->z)
                  << "\n";
            a << "  endloop\n endfacet\n";
            for (const Vec3d* p : {&n, &p0, &p1, &p2})
                for (double c : {p->x, p->y, p->z}) putBinary(bin, float(c), false);
            putBinary(bin, std::uint16_t(0), false);
        }
        a << "endsolid " << s.name << "\n";
        put(d / (s.name + "_ascii.stl"), a.str());
        put(d / (s.name + "_binary.stl"), bin);
    }
}

void sceneSeeds(const fs::path& d) {
    const std::string tf =
        R"("transfer_function": {"points": [[0, 0, 0, 1, 0.5], [0.5, 1, 0.5, 0, 2], [1, 1, 1, 1, 4]]})";
    put(d / "still.json", R"({"mesh": "mesh.vtu", "field": "density",
 "camera": {"eye": [3, 2, 1], "target": [0.5, 0.5, 0.5], "up": [0, 0, 1], "fov_y": 35},
 "image": {"width": 64, "height": 48}, )" +
                              tf + R"(, "termination": 0.01})");
    put(d / "ortho_render.json", R"({"mesh": "/abs/mesh.vtk", "field": "f",
 "camera": {"eye": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0], "ortho_height": 2.5},
 "image": {"width": 16, "height": 16}, )" +
                                     tf + R"(,
 "render": {"method": "lanes", "slots": 8, "ways": 4, "exit_hints": true, "tile": 16,
            "threads": 2, "integrator": "exact", "aov_depth": true, "depth_threshold": 0.9,
            "aov_crossings": true}})");
    put(d / "orbit.json", R"({"mesh": "frame_###.vtu", "field": "density", )" + tf + R"(,
 "frames": {"orbit": {"center": [0, 0, 0], "radius": 4, "count": 36, "up": [0, 0, 1],
            "elevation_deg": 25, "fov_y": 30}},
 "first_frame": 10, "image": {"width": 32, "height": 32}})");
    put(d / "frames.json", R"({"mesh": "m.node", "field": "attr0", )" + tf + R"(,
 "frames": [{"eye": [1, 2, 3], "target": [0, 0, 0]},
            {"eye": [-1, 2, 3], "target": [0, 0, 0], "up": [0, 1, 0], "fov_y": 60}],
 "render": {"method": "bunyk", "integrator": "vf"}, "first_frame": -3})");
}

/// OpenVDB writes a random UUID into every file (36 characters after the magic, the versions
/// and the offsets flag): a fixed one keeps the seeds, and so the replays' mutations, the same
/// bytes on every run.
void fixVdbUuid(const fs::path& file) {
    std::FILE* fp = std::fopen(file.c_str(), "r+b");
    char uuid[36];
    if (!fp || std::fseek(fp, 21, SEEK_SET) != 0 || std::fread(uuid, 1, 36, fp) != 36 ||
        uuid[8] != '-' || uuid[13] != '-' || uuid[18] != '-' || uuid[23] != '-')
        fail<IoError>(file.string(), ": no UUID where OpenVDB 10 writes it");
    const char fixed[] = "00000000-0000-4000-8000-000000000000";
    if (std::fseek(fp, 21, SEEK_SET) != 0 || std::fwrite(fixed, 1, 36, fp) != 36 ||
        std::fclose(fp) != 0)
        fail<IoError>(file.string(), ": cannot write");
}

void vdbSeeds(const fs::path& d) {
    // Coarse voxels: a VDB's size is its leaves (512 voxels each), so these stay at 20-40 KB.
    ExampleVdbOptions o;
    o.kind = ExampleVdbKind::Smoke;
    o.voxelSize = 1.0;
    writeExampleVdb((d / "smoke.vdb").string(), o);
    o.kind = ExampleVdbKind::Cloud;
    o.voxelSize = 0.7;
    writeExampleVdb((d / "cloud.vdb").string(), o);
    for (const char* f : {"smoke.vdb", "cloud.vdb"}) fixVdbUuid(d / f);
}

void exrSeeds(const fs::path& d) {
    const int w = fuzz::kExrSeedWidth, h = fuzz::kExrSeedHeight;
    Image img(w, h);
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            float* p = img.pixel(i, j);
            p[0] = 0.1f * float(i);
            p[1] = 0.2f * float(j);
            p[2] = 0.5f;
            p[3] = (i + j) % 2 ? 1.f : 0.25f;
        }
    writeExr((d / "rgba.exr").string(), img, {{"tetcast:camera", "eye 1 2 3"}});
    img.extra["Z"].assign(std::size_t(w) * std::size_t(h), 2.5f);
    img.extra["crossings"].assign(std::size_t(w) * std::size_t(h), 7.f);
    writeExr((d / "aov.exr").string(), img, {{"software", "tetcast fuzz seed"}});
}

const std::map<std::string, std::function<void(const fs::path&)>>& writers() {
    static const std::map<std::string, std::function<void(const fs::path&)>> w = {
        {"vtu", vtuSeeds}, {"vtk", vtkSeeds}, {"tetgen", tetgenSeeds}, {"off", offSeeds},
        {"ply", plySeeds}, {"obj", objSeeds}, {"stl", stlSeeds},       {"scene", sceneSeeds},
        {"vdb", vdbSeeds}, {"exr", exrSeeds}};
    return w;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: fuzz_make_seeds OUTDIR [HARNESS...]\n");
        return 2;
    }
    try {
        const fs::path out = argv[1];
        std::set<std::string> want(argv + 2, argv + argc);
        for (const auto& [name, write] : writers()) {
            if (!want.empty() && !want.count(name)) continue;
            const fs::path d = out / name;
            fs::remove_all(d);
            fs::create_directories(d);
            write(d);
        }
        for (const std::string& w : want)
            if (!writers().count(w)) fail<ValueError>("fuzz_make_seeds: no harness '", w, "'");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    }
    return 0;
}
