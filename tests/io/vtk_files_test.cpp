// Files written by real VTK 9 (tests/data/io/make_vtk_files.py) against the values it
// recorded in expected.json.
#include <cmath>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <tetcast/core/error.h>
#include <tetcast/io/mesh_io.h>

namespace tetcast {
namespace {

const std::string kDataDir = std::string(TETCAST_SOURCE_DIR) + "/tests/data/io/";

nlohmann::json loadExpected() {
    std::ifstream in(kDataDir + "expected.json");
    return nlohmann::json::parse(in);
}

void expectNear(double want, double got, double tol, const std::string& what) {
    if (tol == 0.0)
        ASSERT_EQ(want, got) << what;
    else
        ASSERT_LE(std::fabs(want - got), tol * std::max(1.0, std::fabs(want))) << what;
}

TEST(VtkFiles, EveryFileHasTheValuesVtkWrote) {
    const nlohmann::json expected = loadExpected();
    ASSERT_GE(expected["files"].size(), 13u);
    for (const auto& [file, info] : expected["files"].items()) {
        SCOPED_TRACE(file);
        const nlohmann::json& data = expected["datasets"][info["dataset"].get<std::string>()];
        const double tol = info["tolerance"];
        const TetMesh mesh = readMesh(kDataDir + file);
        const auto& pts = data["points"];
        const auto& tets = data["tets"];
        ASSERT_EQ(mesh.points.size() * 3, pts.size());
        ASSERT_EQ(mesh.tets.size() * 4, tets.size());
        for (std::size_t i = 0; i < pts.size(); ++i)
            expectNear(pts[i].get<double>(), mesh.points[i / 3][i % 3], tol,
                       "point coordinate " + std::to_string(i));
        for (std::size_t i = 0; i < tets.size(); ++i)
            ASSERT_EQ(tets[i].get<Index>(), mesh.tets[i / 4][i % 4]) << "tet id " << i;
        // The 3-component "velocity" array is kept as a vector; every array becomes a field.
        const ScalarField* velocity = mesh.findField("velocity");
        ASSERT_NE(velocity, nullptr);
        EXPECT_EQ(velocity->components, 3);
        EXPECT_EQ(velocity->values.size(), mesh.points.size() * 3);
        for (std::size_t i = 0; i < velocity->values.size(); ++i)  // VTK wrote the points
            expectNear(pts[i].get<double>(), velocity->values[i], 1e-6, "velocity");
        ASSERT_EQ(mesh.fields.size(), data["fields"].size() + 1);
        for (const auto& [name, f] : data["fields"].items()) {
            const ScalarField* got = mesh.findField(name);
            ASSERT_NE(got, nullptr) << name;
            EXPECT_EQ(got->association, f["association"] == "point" ? FieldAssociation::Point
                                                                    : FieldAssociation::Cell);
            const auto& values = f["values"];
            ASSERT_EQ(got->values.size(), values.size()) << name;
            for (std::size_t i = 0; i < values.size(); ++i)
                expectNear(values[i].get<double>(), got->values[i], tol,
                           name + "[" + std::to_string(i) + "]");
        }
    }
}

TEST(VtkFiles, HexahedronAmongTetsBecomesTets) {
    for (const char* file : {"vtk_hexahedron.vtu", "vtk_hexahedron.vtk"}) {
        SCOPED_TRACE(file);
        MeshReadReport report;
        const TetMesh mesh = readMesh(kDataDir + file, &report);
        EXPECT_EQ(report.cellsOfType[12], 1u);
        EXPECT_GE(report.cellsOfType[10], 1u);
        EXPECT_EQ(report.tetsMade, mesh.tets.size());
        EXPECT_EQ(mesh.tets.size(), report.cellsOfType[10] + 6);
    }
}

}  // namespace
}  // namespace tetcast
