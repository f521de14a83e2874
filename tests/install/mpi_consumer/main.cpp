// Consumer of an installed tetcast::mpi: every rank takes tiles from the shared dealer and its
// block of pieces; rank 0 prints "mpi ok" if every tile and piece went to exactly one rank.
#include <cstdint>
#include <cstdio>

#include <mpi.h>

#include <tetcast/mpi/distributed_render.h>
#include <tetcast/mpi/tile_dealer.h>

int main(int argc, char** argv) {
    MPI_Init(&argc, &argv);
    int rank = 0, size = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    std::int64_t mine[2] = {0, 0};
    {
        tetcast::mpi::TileDealer dealer(MPI_COMM_WORLD);
        dealer.reset();
        std::int64_t b = 0, e = 0;
        while (dealer.take(1000, b, e)) mine[0] += e - b;
        mine[1] = std::int64_t(tetcast::mpi::piecesOfRank(8, rank, size).size());
    }
    std::int64_t all[2] = {0, 0};
    MPI_Reduce(mine, all, 2, MPI_INT64_T, MPI_SUM, 0, MPI_COMM_WORLD);
    const bool ok = all[0] == 1000 && all[1] == 8;
    if (rank == 0) std::printf("%d ranks: %s\n", size, ok ? "mpi ok" : "mpi WRONG");
    MPI_Finalize();
    return rank == 0 && !ok ? 1 : 0;
}
