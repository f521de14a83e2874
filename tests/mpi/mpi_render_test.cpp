// The distributed render under mpirun -np 1, 2, 4: a partitioned box and torus knot give the
// single-process image; a failing rank fails the whole job with one agreed error, no hang.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <mpi.h>

#include <tetcast/core/error.h>
#include <tetcast/io/pvtu_io.h>
#include <tetcast/mpi/collective.h>
#include <tetcast/mpi/distributed_render.h>
#include <tetcast/mpi/image_space_render.h>
#include <tetcast/mpi/mesh_broadcast.h>
#include <tetcast/mpi/tile_dealer.h>
#include <tetcast/render/prepare_mesh.h>
#include <tetcast/render/renderer.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/mesh_reorder.h>
#include <tetcast/tet/partition.h>
#include <tetcast/tet/validation.h>

#include "render/reference.h"
#include "support/piece_grids.h"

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
    RenderSettings s = testdata::pieceGridSettings(cam, field, 64, 50);
    s.options.threads = 1;
    return s;
}

// The whole grid prepared and rendered as one process does it (prepareMesh).
Image singleProcess(TetMesh m, const RenderSettings& s, RenderStats* st) {
    return prepareMesh(m).renderer->render(s, st);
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
    checkGrid(testdata::fieldBox(), "box");
}

TEST(MpiRender, KnotPiecesGiveTheSingleProcessImage) {
    const TetMesh knot = testdata::fieldKnot(24);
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

// Image space: every rank the whole grid, the tiles dealt; the single process's bits.
// nodeKey: -1 the real node (the image through shared memory); >= 0 stand-in nodes of the
// ranks with equal keys (tiles dealt per node, the image gathered in messages).
void checkImageSpace(TetMesh whole, const std::string& name, int nodeKey = -1) {
    const PreparedMesh prepared = prepareMesh(whole);
    Renderer& mine = *prepared.renderer;
    mpi::TileDealer dealer(MPI_COMM_WORLD, nodeKey);
    for (const Camera& cam : {reftest::perspective({3.1, -2.2, 1.7}, {0, 0, 0}),
                              reftest::ortho({0.3, 5, 0.2}, {0, 0, 0}, 3.2, {0, 0, 1}),
                              reftest::perspective({0.85, 0.02, 0.01}, {0, 1, 0.2}, {0, 0, 1}, 70)})
        for (const char* field : {"f", "cell"})
            for (int threads : {1, 2}) {
                RenderSettings s = settings(cam, field);
                s.options.threads = threads;
                // Early termination and both extra channels work as in one process.
                s.termination = threads == 2 ? 0.02 : 0.0;
                s.options.aovDepth = s.options.aovCrossings = threads == 2;
                s.options.tile = threads == 2 ? 4 : 0;
                nlohmann::json perRank, summed;
                mpi::ImageSpaceStats st;
                const Image img =
                    mpi::renderImageSpace(MPI_COMM_WORLD, mine, dealer, s, &st, &perRank, &summed);
                const std::uint64_t tiles = st.tiles;
                std::uint64_t allTiles = 0;
                MPI_Allreduce(&tiles, &allTiles, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
                const int t = st.render.tile;
                EXPECT_EQ(allTiles,
                          std::uint64_t(((s.width + t - 1) / t) * ((s.height + t - 1) / t)));
                if (worldRank() != 0) {
                    EXPECT_EQ(img.width, 0);
                    continue;
                }
                RenderStats ref;
                const Image want = singleProcess(whole, s, &ref);
                const std::string what = name + " " + field + " threads " + std::to_string(threads);
                EXPECT_TRUE(img.rgba == want.rgba) << what;
                EXPECT_TRUE(img.extra == want.extra) << what;
                EXPECT_EQ(img.extra.size(), threads == 2 ? 2u : 0u) << what;
                EXPECT_EQ(summed["crossings"].get<std::uint64_t>(), ref.crossings) << what;
                EXPECT_EQ(summed["rays"].get<std::uint64_t>(), ref.rays) << what;
                EXPECT_EQ(summed["lost_rays"].get<std::uint64_t>(), 0u) << what;
                EXPECT_EQ(summed["tiles"].get<std::uint64_t>(), allTiles) << what;
                EXPECT_EQ(perRank.size(), std::size_t(worldSize()));
            }
}

TEST(MpiImageSpace, BoxIsTheSingleProcessImageBitForBit) {
    checkImageSpace(testdata::fieldBox(), "box");
}

TEST(MpiImageSpace, KnotIsTheSingleProcessImageBitForBit) {
    const TetMesh knot = testdata::fieldKnot(24);
    checkImageSpace(knot, "knot");
    checkImageSpace(knot, "knot on stand-in nodes", worldRank() % 2);
}

TEST(MpiImageSpace, EveryTileIsDealtOnceOnOneNodeAndOnSeveral) {
    // nodeKey -1: the real node; rank % 2 and rank: two and worldSize() stand-in nodes.
    for (int split : {0, 1, 2})
        for (std::int64_t numTiles : {1, 7, 64, 65, 1000, 4099}) {
            const int key = split == 0 ? -1 : split == 1 ? worldRank() % 2 : worldRank();
            mpi::TileDealer dealer(MPI_COMM_WORLD, key);
            for (int round = 0; round < 2; ++round) {  // reset() starts the frame over
                dealer.reset();
                std::vector<std::int64_t> mine;
                std::int64_t b = 0, e = 0;
                while (dealer.take(numTiles, b, e)) {
                    ASSERT_LT(b, e);
                    ASSERT_LE(e - b, mpi::TileDealer::kMaxTake);
                    for (std::int64_t t = b; t < e; ++t) mine.push_back(t);
                }
                const auto taken = dealer.taken();
                std::size_t n = 0;
                for (const auto& [tb, te] : taken) n += std::size_t(te - tb);
                EXPECT_EQ(n, mine.size());
                int count = int(mine.size());
                const std::size_t ranks = std::size_t(worldSize());
                std::vector<int> counts(ranks), displs(ranks);
                MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
                for (int r = 1; r < worldSize(); ++r)
                    displs[std::size_t(r)] =
                        displs[std::size_t(r - 1)] + counts[std::size_t(r - 1)];
                std::vector<std::int64_t> all(std::size_t(displs.back() + counts.back()));
                MPI_Allgatherv(mine.data(), count, MPI_INT64_T, all.data(), counts.data(),
                               displs.data(), MPI_INT64_T, MPI_COMM_WORLD);
                std::sort(all.begin(), all.end());
                ASSERT_EQ(all.size(), std::size_t(numTiles)) << split << " " << numTiles;
                for (std::int64_t t = 0; t < numTiles; ++t) ASSERT_EQ(all[std::size_t(t)], t);
            }
        }
}

TEST(MpiImageSpace, GridSizesFromHeadersDecideWhoHoldsTheGrid) {
    TetMesh box = makeBoxGrid(5, 4, 3, {0, 0, 0}, {1, 1, 1});
    addPointField(box, "f", [](const Vec3d& q) { return q.x; });
    const std::string path = writeGrid(box, 3, "sizes");
    const auto [tets, points] = mpi::gridSizeFromHeaders(path);
    EXPECT_EQ(tets, box.numTets());
    // Shared vertices are counted in each piece: at least the grid's.
    EXPECT_GE(points, box.points.size());
    EXPECT_EQ(mpi::gridSizeFromHeaders(path + ".missing").first, 0u);
    EXPECT_TRUE(mpi::everyRankHolds(MPI_COMM_WORLD, mpi::gridPeakBytes(tets, points)));
    EXPECT_FALSE(mpi::everyRankHolds(MPI_COMM_WORLD, std::uint64_t(1) << 62));
}

TEST(MpiImageSpace, TheBroadcastMeshIsRootsBitForBit) {
    TetMesh box = makeBoxGrid(6, 5, 4, {0, 0, 0}, {1, 1, 1});
    addPointField(box, "f", [](const Vec3d& q) { return q.x * q.y + 0.1; });
    addCellField(box, "cell", [](const Vec3d& q) { return q.z; });
    box.addField("v", FieldAssociation::Point, std::vector<double>(3 * box.numPoints(), 0.25), 3);
    ValidationOptions vo;
    TetAdjacency adj;
    validateMesh(box, vo, nullptr, &adj);
    mortonOrder(box, &adj);
    for (bool shared : {true, false}) {
        TetMesh mesh;
        TetAdjacency got;
        if (worldRank() == 0) {
            mesh = box;
            got = adj;
        } else {
            mesh = makeBoxGrid(2, 2, 2, {0, 0, 0}, {1, 1, 1});  // replaced, not added to
        }
        mpi::broadcastMesh(MPI_COMM_WORLD, 0, mesh, got, shared);
        EXPECT_TRUE(mesh.points == box.points);
        EXPECT_TRUE(mesh.tets == box.tets);
        ASSERT_EQ(mesh.fields.size(), 3u);
        for (std::size_t k = 0; k < 3; ++k) {
            EXPECT_EQ(mesh.fields[k].name, box.fields[k].name);
            EXPECT_EQ(mesh.fields[k].association, box.fields[k].association);
            EXPECT_EQ(mesh.fields[k].components, box.fields[k].components);
            EXPECT_TRUE(mesh.fields[k].values == box.fields[k].values);
        }
        EXPECT_TRUE(got.across == adj.across);
        EXPECT_EQ(got.numFaces, adj.numFaces);
        EXPECT_EQ(got.numBoundaryFaces, adj.numBoundaryFaces);
    }
}

TEST(MpiImageSpace, OneRanksBadSettingIsEveryRanksError) {
    TetMesh box = makeBoxGrid(4, 4, 4, {0, 0, 0}, {1, 1, 1});
    addPointField(box, "f", [](const Vec3d& q) { return q.x; });
    ValidationOptions vo;
    TetAdjacency adj;
    validateMesh(box, vo, nullptr, &adj);
    Renderer r(box, std::move(adj));
    mpi::TileDealer dealer(MPI_COMM_WORLD);
    RenderSettings s = settings(reftest::perspective({3, 2, 1}, {0.5, 0.5, 0.5}), "f");
    if (worldRank() == worldSize() - 1) s.field = "nope";
    EXPECT_THROW(mpi::renderImageSpace(MPI_COMM_WORLD, r, dealer, s), mpi::JobError);
    s.field = "f";
    EXPECT_NO_THROW(mpi::renderImageSpace(MPI_COMM_WORLD, r, dealer, s));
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
