// Reading a hexahedral grid (split into tets on load) against reading the same grid already
// split into tets: an n^3 hex .vtu (appended raw or zlib, Int64 ids, a point field), the tets
// tetcast makes of it written back as .vtu the same way, and the grid as a .vts. Runs alternate
// the files; the ratio is the median of per-run ratios (the machine is shared and noisy).
// Usage: bench_hex_read [hexes per side = 60] [scratch dir = /tmp] [runs = 7]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/memory.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/io/vtu_io.h>

#include "support/bench_timing.h"

namespace {

template <typename T>
void append(std::string& out, const std::vector<T>& v) {
    const std::uint64_t bytes = v.size() * sizeof(T);
    out.append(reinterpret_cast<const char*>(&bytes), 8);
    out.append(reinterpret_cast<const char*>(v.data()), bytes);
}

// A jittered n^3 hex grid as VTK's XML writer writes it (appended raw, UInt64 headers); or,
// `structured`, the same points as a StructuredGrid.
std::string hexGridXml(int n, bool structured) {
    const int m = n + 1;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> jitter(-0.2, 0.2);
    std::vector<double> pts, field;
    for (int k = 0; k < m; ++k)
        for (int j = 0; j < m; ++j)
            for (int i = 0; i < m; ++i) {
                const double x = i + jitter(rng), y = j + jitter(rng), z = k + jitter(rng);
                pts.insert(pts.end(), {x, y, z});
                field.push_back(x * y + z);
            }
    std::string appended, xml = "<?xml version=\"1.0\"?>\n<VTKFile type=\"";
    const std::string np = std::to_string(std::size_t(m) * m * m);
    const std::string nc = std::to_string(std::size_t(n) * n * n);
    auto array = [&](const char* type, const char* name, int comps) {
        xml += "<DataArray type=\"" + std::string(type) + "\" Name=\"" + name +
               "\" NumberOfComponents=\"" + std::to_string(comps) +
               "\" format=\"appended\" offset=\"" + std::to_string(appended.size()) + "\"/>\n";
    };
    if (structured) {
        const std::string e =
            "0 " + std::to_string(n) + " 0 " + std::to_string(n) + " 0 " + std::to_string(n);
        xml +=
            "StructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
            "header_type=\"UInt64\">\n<StructuredGrid WholeExtent=\"" +
            e + "\">\n<Piece Extent=\"" + e + "\">\n<PointData>\n";
    } else {
        xml +=
            "UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
            "header_type=\"UInt64\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"" +
            np + "\" NumberOfCells=\"" + nc + "\">\n<PointData>\n";
    }
    array("Float64", "f", 1);
    append(appended, field);
    xml += "</PointData>\n<Points>\n";
    array("Float64", "Points", 3);
    append(appended, pts);
    xml += "</Points>\n";
    if (!structured) {
        std::vector<std::int64_t> conn, offsets;
        std::vector<std::uint8_t> types;
        auto id = [&](int i, int j, int k) { return std::int64_t(i + m * (j + m * k)); };
        for (int k = 0; k < n; ++k)
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i) {
                    conn.insert(conn.end(), {id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k),
                                             id(i, j + 1, k), id(i, j, k + 1), id(i + 1, j, k + 1),
                                             id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
                    offsets.push_back(std::int64_t(conn.size()));
                    types.push_back(12);
                }
        xml += "<Cells>\n";
        array("Int64", "connectivity", 1);
        append(appended, conn);
        array("Int64", "offsets", 1);
        append(appended, offsets);
        array("UInt8", "types", 1);
        append(appended, types);
        xml += "</Cells>\n";
    }
    xml += structured ? "</Piece>\n</StructuredGrid>\n" : "</Piece>\n</UnstructuredGrid>\n";
    xml += "<AppendedData encoding=\"raw\">\n_" + appended + "\n</AppendedData>\n</VTKFile>\n";
    return xml;
}

}  // namespace

int main(int argc, char** argv) {
    using namespace tetcast;
    const int n = argc > 1 ? std::atoi(argv[1]) : 60;
    const std::string dir = argc > 2 ? argv[2] : "/tmp";
    const int runs = argc > 3 ? std::atoi(argv[3]) : 7;
    const std::string hexPath = dir + "/bench_hex.vtu", tetPath = dir + "/bench_hex_tets.vtu";
    const std::string vtsPath = dir + "/bench_hex.vts";
    writeBytesAtomically(hexPath, hexGridXml(n, false));
    writeBytesAtomically(vtsPath, hexGridXml(n, true));
    MeshReadReport report;
    const TetMesh split = readMesh(hexPath, &report);
    MeshWriteOptions raw;
    raw.vtuEncoding = VtuEncoding::Appended;
    raw.compress = false;
    writeMesh(split, tetPath, raw);
    std::printf("grid: %d^3 hexes -> %zu tets (%llu Steiner points), %zu points\n", n,
                split.numTets(), static_cast<unsigned long long>(report.steinerPoints),
                split.numPoints());
    std::printf("files: hex .vtu %.1f MB, tet .vtu %.1f MB, .vts %.1f MB\n",
                double(std::filesystem::file_size(hexPath)) / 1e6,
                double(std::filesystem::file_size(tetPath)) / 1e6,
                double(std::filesystem::file_size(vtsPath)) / 1e6);
    std::vector<double> tHex, tTet, tVts, ratio, ratioVts;
    for (int r = 0; r < runs; ++r) {
        auto t0 = std::chrono::steady_clock::now();
        const TetMesh a = readMesh(tetPath);
        tTet.push_back(bench::secondsSince(t0));
        t0 = std::chrono::steady_clock::now();
        const TetMesh b = readMesh(hexPath);
        tHex.push_back(bench::secondsSince(t0));
        t0 = std::chrono::steady_clock::now();
        const TetMesh c = readMesh(vtsPath);
        tVts.push_back(bench::secondsSince(t0));
        if (a.numTets() != b.numTets() || b.numTets() != c.numTets()) {
            std::fprintf(stderr, "tet counts differ\n");
            return 1;
        }
        ratio.push_back(tHex.back() / tTet.back());
        ratioVts.push_back(tVts.back() / tTet.back());
    }
    std::printf("read tets .vtu  median %.3f s\n", bench::median(tTet));
    std::printf("read hex .vtu   median %.3f s  ratio to tets %.2f (median of %d per-run ratios)\n",
                bench::median(tHex), bench::median(ratio), runs);
    std::printf("read .vts       median %.3f s  ratio to tets %.2f\n", bench::median(tVts),
                bench::median(ratioVts));
    std::printf("peak RSS %.0f MB\n", double(peakRssBytes()) / 1e6);
    std::filesystem::remove(hexPath);
    std::filesystem::remove(tetPath);
    std::filesystem::remove(vtsPath);
    return 0;
}
