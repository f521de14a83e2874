// The distributed render under mpirun -np 1, 2, 4: a partitioned box and torus knot give the
// single-process image; a failing rank fails the whole job with one agreed error, no hang.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <mpi.h>

#include <tetcast/core/error.h>
#include <tetcast/io/pvtu_io.h>
#include <tetcast/mpi/collective.h>
#include <tetcast/mpi/distributed_render.h>
#include <tetcast/render/renderer.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/mesh_reorder.h>
#include <tetcast/tet/partition.h>
#include <tetcast/tet/validation.h>

#include "render/reference.h"
#include "render/voxel_knot.h"

using namespace tetcast;

namespace {

int worldRank() {
    int r = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &r);
    return r;
}
int worldSize() {
    int s = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &s);
    return s;
}

// Rank 0 writes the .pvtu; every rank waits for it. A folder per job size: ctest may run the
// -np variants side by side.
std::string writeGrid(const TetMesh& m, int pieces, const std::string& name) {
    const std::string dir = std::string(TETCAST_TEST_TMP) + "/np" + std::to_string(worldSize());
    const std::string path = dir + "/" + name + ".pvtu";
    if (worldRank() == 0) {
        std::filesystem::create_directories(dir);
        writePvtu(m, partitionTets(m, pieces), pieces, path);
    }
    MPI_Barrier(MPI_COMM_WORLD);
    return path;
}

RenderSettings settings(const Camera& cam, const std::string& field) {
    RenderSettings s;
    s.camera = cam;
    s.width = 64;
    s.height = 50;
    s.field = field;
    s.transferFunction = TransferFunction(
        {0.0, 0.5, 1.0}, {{0.1, 0.2, 0.9, 2.0}, {0.9, 0.6, 0.2, 5.0}, {1.0, 1.0, 0.3, 3.0}});
    s.options.threads = 1;
    return s;
}

Image singleProcess(TetMesh m, const RenderSettings& s, RenderStats* st) {
    ValidationOptions vo;
    TetAdjacency adj;
    validateMesh(m, vo, nullptr, &adj);
    mortonOrder(m, &adj);
    Renderer r(m, std::move(adj));
    return r.render(s, st);
}

void checkGrid(const TetMesh& whole, const std::string& name) {
    for (int pieces : {1, 4, 3}) {
        const std::string path = writeGrid(whole, pieces, name + std::to_string(pieces));
        mpi::RankPieces rp;
        mpi::loadRankPieces(MPI_COMM_WORLD, rp, path, 1);
        for (const Camera& cam :
             {reftest::perspective({3.1, -2.2, 1.7}, {0, 0, 0}),
              reftest::ortho({0.3, 5, 0.2}, {0, 0, 0}, 3.2, {0, 0, 1}),
              reftest::perspective({0.85, 0.02, 0.01}, {0, 1, 0.2}, {0, 0, 1}, 70)})
            for (const char* field : {"f", "cell"}) {
                const RenderSettings s = settings(cam, field);
                nlohmann::json perRank, summed;
                const Image img =
                    mpi::renderDistributed(MPI_COMM_WORLD, rp, s, nullptr, &perRank, &summed);
                if (worldRank() != 0) {
                    EXPECT_EQ(img.width, 0);
                    continue;
                }
                RenderStats st;
                const Image ref = singleProcess(whole, s, &st);
                const std::string what = name + " pieces " + std::to_string(pieces) + " " + field;
                EXPECT_LE(reftest::maxAbsDiff(ref, img), 1e-6) << what;
                EXPECT_EQ(summed["lost_rays"].get<std::uint64_t>(), 0u) << what;
                EXPECT_EQ(summed["nan_pixels"].get<std::uint64_t>(), 0u) << what;
                EXPECT_EQ(summed["crossings"].get<std::uint64_t>(), st.crossings) << what;
                EXPECT_EQ(perRank.size(), std::size_t(worldSize()));
            }
    }
}

TEST(MpiRender, BoxPiecesGiveTheSingleProcessImage) {
    TetMesh box = makeBoxGrid(9, 8, 7, {-1, -1, -0.6}, {1, 1, 0.6});
    addPointField(box, "f", [](const Vec3d& q) { return 0.5 + 0.4 * std::sin(2 * q.x) * q.y; });
    addCellField(box, "cell", [](const Vec3d& q) { return 0.5 + 0.3 * q.z; });
    checkGrid(box, "box");
}

TEST(MpiRender, KnotPiecesGiveTheSingleProcessImage) {
    TetMesh knot = testdata::voxelKnot(24);
    addPointField(knot, "f", [](const Vec3d& q) { return 0.5 + 0.5 * std::sin(3 * q.x) * q.y; });
    addCellField(knot, "cell", [](const Vec3d& q) { return 0.5 + 0.4 * q.x; });
    checkGrid(knot, "knot");
}

TEST(MpiRender, OneRanksErrorIsEveryRanksError) {
    // agree: the lowest failing rank's message, on every rank.
    const int last = worldSize() - 1;
    try {
        mpi::agree(MPI_COMM_WORLD, worldRank() == last ? "piece 7 is bad" : "");
        ADD_FAILURE() << "no error";
    } catch (const mpi::JobError& e) {
        const std::string want = worldSize() > 1
                                     ? "rank " + std::to_string(last) + ": piece 7 is bad"
                                     : "piece 7 is bad";
        EXPECT_EQ(std::string(e.what()), want);
    }
    EXPECT_NO_THROW(mpi::agree(MPI_COMM_WORLD, ""));
    // A missing piece file: the rank that has it fails, every rank throws, none hangs.
    TetMesh box = makeBoxGrid(4, 4, 4, {0, 0, 0}, {1, 1, 1});
    addPointField(box, "f", [](const Vec3d& q) { return q.x; });
    const int pieces = std::max(2, worldSize());
    const std::string path = writeGrid(box, pieces, "missing");
    if (worldRank() == 0) {
        const std::vector<std::string> files = pvtuPieceFiles(path);
        std::filesystem::remove(files.back());
    }
    MPI_Barrier(MPI_COMM_WORLD);
    mpi::RankPieces rp;
    try {
        mpi::loadRankPieces(MPI_COMM_WORLD, rp, path, 1);
        ADD_FAILURE() << "no error";
    } catch (const mpi::JobError& e) {
        EXPECT_NE(std::string(e.what()).find("missing_" + std::to_string(pieces - 1) + ".vtu"),
                  std::string::npos)
            << e.what();
    }
    // A bad setting on every rank (an unknown field) is one error too.
    const std::string good = writeGrid(box, pieces, "good");
    mpi::loadRankPieces(MPI_COMM_WORLD, rp, good, 1);
    RenderSettings s = settings(reftest::perspective({3, 2, 1}, {0.5, 0.5, 0.5}), "nope");
    EXPECT_THROW(mpi::renderDistributed(MPI_COMM_WORLD, rp, s), mpi::JobError);
    s.field = "f";
    EXPECT_NO_THROW(mpi::renderDistributed(MPI_COMM_WORLD, rp, s));
}

}  // namespace

int main(int argc, char** argv) {
    MPI_Init(&argc, &argv);
    ::testing::InitGoogleTest(&argc, argv);
    // One rank's report is enough when all pass; every rank reports its failures.
    if (worldRank() != 0) {
        auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
        delete listeners.Release(listeners.default_result_printer());
    }
    int failed = RUN_ALL_TESTS();
    int anyFailed = 0;
    MPI_Allreduce(&failed, &anyFailed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    MPI_Finalize();
    return anyFailed;
}
