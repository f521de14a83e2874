// Seeded mutation fuzzing of every reader: truncations, byte flips, absurd numbers, wrong
// type names, broken base64 and zlib. Each outcome must be a valid TetMesh or an IoError:
// no crash, no other exception, no huge allocation (the fuzz harnesses' operator new,
// large_allocation_guard.cpp, refuses one over 64 MiB: a std::bad_alloc, which fails), and
// bounded time.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/io/tetgen_files_io.h>
#include <tetcast/io/vtk_legacy_io.h>
#include <tetcast/io/vtu_io.h>
#include <tetcast/tet/generators.h>

#include "large_allocation_guard.h"

namespace tetcast {
namespace {

enum class Reader { Vtu, Legacy, TetGenNode, TetGenEle };

struct Seed {
    std::string name;
    Reader reader;
    std::string bytes;
    std::string other;  // the partner file of a TetGen pair
};

std::vector<Seed> makeSeeds() {
    TetMesh mesh = makeBoxGrid(2, 2, 1, {0.25, 0, 0}, {1, 1.0 / 3.0, 0.5});
    addPointField(mesh, "p", [](const Vec3d& p) { return p.x - p.z; });
    addCellField(mesh, "c", [](const Vec3d& p) { return p.y; });
    std::vector<Seed> seeds;
    for (VtuEncoding e : {VtuEncoding::Ascii, VtuEncoding::Binary, VtuEncoding::Appended})
        for (bool z : {false, true}) {
            if (e == VtuEncoding::Ascii && z) continue;
            MeshWriteOptions o;
            o.vtuEncoding = e;
            o.compress = z;
            seeds.push_back({"tetcast.vtu enc " + std::to_string(int(e)) + " z" + std::to_string(z),
                             Reader::Vtu,
                             vtuBytes(mesh, o),
                             {}});
        }
    for (bool binary : {false, true}) {
        MeshWriteOptions o;
        o.legacyBinary = binary;
        seeds.push_back({std::string("tetcast.vtk ") + (binary ? "binary" : "ascii"),
                         Reader::Legacy,
                         vtkLegacyBytes(mesh, o),
                         {}});
    }
    const auto [node, ele] = tetGenTexts(mesh);
    seeds.push_back({"tetcast.node", Reader::TetGenNode, node, ele});
    seeds.push_back({"tetcast.ele", Reader::TetGenEle, ele, node});
    // Files written by VTK itself.
    const std::filesystem::path dir = std::filesystem::path(TETCAST_SOURCE_DIR) / "tests/data/io";
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        const std::string ext = entry.path().extension().string();
        if (ext != ".vtu" && ext != ".vtk") continue;
        seeds.push_back({entry.path().filename().string(),
                         ext == ".vtu" ? Reader::Vtu : Reader::Legacy,
                         readFileBytes(entry.path().string()),
                         {}});
    }
    std::sort(seeds.begin(), seeds.end(),
              [](const Seed& a, const Seed& b) { return a.name < b.name; });
    return seeds;
}

TetMesh readSeed(const Seed& s, const std::string& bytes) {
    switch (s.reader) {
        case Reader::Vtu:
            return readVtuBytes(bytes, "fuzz.vtu");
        case Reader::Legacy:
            return readVtkLegacyBytes(bytes, "fuzz.vtk");
        case Reader::TetGenNode:
            return readTetGenText(bytes, s.other, "fuzz.node", "fuzz.ele");
        case Reader::TetGenEle:
            return readTetGenText(s.other, bytes, "fuzz.node", "fuzz.ele");
    }
    return {};
}

// A mesh that a reader returns must be consistent, whatever the input was.
void checkMesh(const TetMesh& m, const std::string& what) {
    for (std::size_t i = 0; i < m.tets.size(); ++i)
        for (Index v : m.tets[i])
            ASSERT_TRUE(v >= 0 && std::size_t(v) < m.points.size()) << what << ": tet " << i;
    for (const auto& f : m.fields)
        ASSERT_EQ(f.values.size(),
                  (f.association == FieldAssociation::Point ? m.points.size() : m.tets.size()) *
                      std::size_t(f.components))
            << what << ": field " << f.name;
}

std::vector<std::string> mutants(const std::string& s, std::mt19937_64& rng) {
    std::vector<std::string> out;
    auto pick = [&](std::size_t n) { return n == 0 ? 0 : std::size_t(rng() % n); };
    // Truncations: 30 evenly spread, 10 random.
    for (int k = 0; k < 30; ++k) out.push_back(s.substr(0, s.size() * std::size_t(k) / 30));
    for (int k = 0; k < 10; ++k) out.push_back(s.substr(0, pick(s.size())));
    // Random byte flips, 1 to 4 bytes each.
    for (int k = 0; k < 40; ++k) {
        std::string m = s;
        const int n = 1 + int(pick(4));
        for (int j = 0; j < n; ++j) m[pick(m.size())] ^= char(1 + pick(255));
        out.push_back(std::move(m));
    }
    // Absurd numbers in place of a run of digits (counts, offsets, ids, sizes).
    static const char* absurd[] = {"0", "-1", "4294967295", "2147483648", "18446744073709551615",
                                   "99999999999999999999", "1e308", "nan", "3",
                                   // Times 3, 4, 5 and 8 these wrap around to small numbers.
                                   "6148914691236517206", "4611686018427387905",
                                   "3689348814741910324", "2305843009213693953"};
    std::vector<std::size_t> runs;
    for (std::size_t i = 0; i < s.size(); ++i)
        if (std::isdigit(static_cast<unsigned char>(s[i])) &&
            (i == 0 || !std::isdigit(static_cast<unsigned char>(s[i - 1]))))
            runs.push_back(i);
    for (int k = 0; k < 30 && !runs.empty(); ++k) {
        const std::size_t at = runs[pick(runs.size())];
        std::size_t end = at;
        while (end < s.size() && std::isdigit(static_cast<unsigned char>(s[end]))) ++end;
        std::string m = s;
        m.replace(at, end - at, absurd[pick(std::size(absurd))]);
        out.push_back(std::move(m));
    }
    // Wrong type names and keywords.
    static const std::pair<const char*, const char*> swaps[] = {
        {"Float64", "Float65"}, {"Int64", "Int3"},
        {"UInt8", "Bit"},       {"double", "dooble"},
        {"int", "vtkIdType"},   {"ascii", "binary"},
        {"appended", "ascii"},  {"raw", "base64"},
        {"CELLS", "CELL"},      {"10", "12"},
        {"UInt64", "UInt32"},   {"LittleEndian", "BigEndian"},
        {"\"3\"", "\"1\""},     {"POINTS", "FIELD"},
        {"vtkZLib", "vtkLZMA"}, {"_", "x"}};
    for (const auto& [from, to] : swaps) {
        const std::size_t at = s.find(from, pick(s.size() / 2));
        if (at == std::string::npos) continue;
        std::string m = s;
        m.replace(at, std::strlen(from), to);
        out.push_back(std::move(m));
    }
    // Broken base64 and zlib: characters outside the alphabet, stray padding, and bytes
    // flipped inside the second half (where the data of most arrays lies).
    for (int k = 0; k < 20; ++k) {
        std::string m = s;
        const std::size_t at = s.size() / 2 + pick(s.size() / 2 + 1);
        if (at >= m.size()) continue;
        m[at] = "*=!\0\xff"[pick(5)];
        out.push_back(std::move(m));
    }
    // Cut out or duplicate a slice.
    for (int k = 0; k < 10; ++k) {
        std::string m = s;
        const std::size_t a = pick(s.size()), n = 1 + pick(64);
        if (k % 2)
            m.erase(a, n);
        else
            m.insert(a, s.substr(a, n));
        out.push_back(std::move(m));
    }
    return out;
}

TEST(MeshIoFuzz, EveryMutantGivesAMeshOrAnIoError) {
    // No reader may allocate more than this for the tiny inputs here, whatever their counts say.
    fuzz::containLargeAllocations(64);
    const std::vector<Seed> seeds = makeSeeds();
    ASSERT_GE(seeds.size(), 20u);
    std::size_t total = 0, valid = 0, errors = 0;
    double worstSeconds = 0;
    std::string worst;
    for (std::size_t si = 0; si < seeds.size(); ++si) {
        const Seed& seed = seeds[si];
        // The unmutated seed itself must read (the hexahedron files must not).
        const bool seedReads = seed.name.find("hexahedron") == std::string::npos;
        if (seedReads) {
            EXPECT_NO_THROW(readSeed(seed, seed.bytes)) << seed.name;
        }
        std::mt19937_64 rng(1234 + si);
        const std::vector<std::string> ms = mutants(seed.bytes, rng);
        for (std::size_t mi = 0; mi < ms.size(); ++mi) {
            const std::string what = seed.name + " mutant " + std::to_string(mi);
            const auto t0 = std::chrono::steady_clock::now();
            try {
                const TetMesh m = readSeed(seed, ms[mi]);
                checkMesh(m, what);
                ++valid;
            } catch (const IoError& e) {
                const std::string msg = e.what();
                EXPECT_EQ(msg.rfind("fuzz.", 0), 0u)
                    << what << ": message does not name the file: " << msg;
                ++errors;
            } catch (const std::exception& e) {
                ADD_FAILURE() << what << ": " << typeid(e).name() << ": " << e.what();
            }
            const double s =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            if (s > worstSeconds) {
                worstSeconds = s;
                worst = what;
            }
            ++total;
        }
    }
    std::printf("%zu mutants: %zu read, %zu IoError; slowest %.4f s (%s)\n", total, valid, errors,
                worstSeconds, worst.c_str());
    EXPECT_GE(total, 2000u);
    EXPECT_GT(errors, total / 2);
    EXPECT_LT(worstSeconds, 2.0) << worst;  // a hang guard, not a performance assertion
}

}  // namespace
}  // namespace tetcast
