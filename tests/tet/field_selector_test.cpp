// selectScalarField: a vector's magnitude and components, in the forms a scene's "field" takes.
#include <gtest/gtest.h>

#include <tetcast/core/error.h>
#include <tetcast/tet/field_selector.h>
#include <tetcast/tet/generators.h>

using namespace tetcast;

namespace {
TetMesh meshWithVector() {
    TetMesh m = makeSingleTet();
    m.addField("s", FieldAssociation::Point, {1, -2, 3, 4});
    m.addField("velocity", FieldAssociation::Point, {3, 4, 0, 1, 2, 2, 0, 0, -5, 1, 1, 1}, 3);
    m.addField("stress", FieldAssociation::Cell, {1, 2, 3, 4, 5, 6, 7, 8, 9}, 9);
    m.addField("a:b", FieldAssociation::Point, {7, 7, 7, 7});
    return m;
}
}  // namespace

TEST(FieldSelector, ScalarsAreTheFieldItself) {
    const TetMesh m = meshWithVector();
    ScalarField storage;
    EXPECT_EQ(&selectScalarField(m, "s", storage), m.findField("s"));
    EXPECT_EQ(&selectScalarField(m, "s:0", storage), m.findField("s"));
    EXPECT_EQ(&selectScalarField(m, "a:b", storage), m.findField("a:b"));
    EXPECT_EQ(selectScalarField(m, "s:magnitude", storage).values,
              (std::vector<double>{1, 2, 3, 4}));
}

TEST(FieldSelector, MagnitudeAndComponents) {
    const TetMesh m = meshWithVector();
    ScalarField storage;
    EXPECT_EQ(selectScalarField(m, "velocity", storage).values,
              (std::vector<double>{5, 3, 5, std::sqrt(3.0)}));
    EXPECT_EQ(selectScalarField(m, "velocity:magnitude", storage).values,
              (std::vector<double>{5, 3, 5, std::sqrt(3.0)}));
    EXPECT_EQ(selectScalarField(m, "velocity:x", storage).values,
              (std::vector<double>{3, 1, 0, 1}));
    EXPECT_EQ(selectScalarField(m, "velocity:1", storage).values,
              (std::vector<double>{4, 2, 0, 1}));
    const ScalarField& z = selectScalarField(m, "velocity:z", storage);
    EXPECT_EQ(z.values, (std::vector<double>{0, 2, -5, 1}));
    EXPECT_EQ(z.association, FieldAssociation::Point);
    const ScalarField& s8 = selectScalarField(m, "stress:8", storage);
    EXPECT_EQ(s8.association, FieldAssociation::Cell);
    EXPECT_EQ(s8.values, (std::vector<double>{9}));
}

TEST(FieldSelector, ErrorsNameTheFieldAndList) {
    const TetMesh m = meshWithVector();
    ScalarField storage;
    try {
        selectScalarField(m, "pressure", storage);
        FAIL();
    } catch (const ValueError& e) {
        EXPECT_STREQ(e.what(),
                     "field 'pressure' is not in the mesh (it has: s, velocity (3 components), "
                     "stress (9 components), a:b)");
    }
    EXPECT_THROW(selectScalarField(m, "velocity:w", storage), ValueError);
    EXPECT_THROW(selectScalarField(m, "velocity:3", storage), ValueError);
    EXPECT_THROW(selectScalarField(m, "s:1", storage), ValueError);
}
