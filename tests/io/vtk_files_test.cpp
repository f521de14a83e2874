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
        // The 3-component "velocity" array is skipped; every scalar array becomes a field.
        EXPECT_EQ(mesh.findField("velocity"), nullptr);
        ASSERT_EQ(mesh.fields.size(), data["fields"].size());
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

TEST(VtkFiles, HexahedronIsNamedWithItsCell) {
    for (const char* file : {"vtk_hexahedron.vtu", "vtk_hexahedron.vtk"}) {
        try {
            readMesh(kDataDir + file);
            ADD_FAILURE() << file << " was read";
        } catch (const IoError& e) {
            const std::string msg = e.what();
            EXPECT_NE(msg.find(file), std::string::npos) << msg;
            EXPECT_NE(msg.find("cell 1 is VTK_HEXAHEDRON (type 12)"), std::string::npos) << msg;
        }
    }
}

}  // namespace
}  // namespace tetcast
