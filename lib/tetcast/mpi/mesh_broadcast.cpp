#include <tetcast/mpi/mesh_broadcast.h>
#include <tetcast/mpi/shared_window.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

namespace tetcast::mpi {

namespace {

// Broadcasts `bytes` bytes at `data` in chunks of at most 1 GiB (MPI counts are ints).
void broadcastBytes(MPI_Comm comm, int root, void* data, std::size_t bytes) {
    constexpr std::size_t kChunk = std::size_t(1) << 30;
    auto* p = static_cast<unsigned char*>(data);
    for (std::size_t at = 0; at < bytes; at += kChunk)
        MPI_Bcast(p + at, int(std::min(kChunk, bytes - at)), MPI_BYTE, root, comm);
}

}  // namespace

void broadcastMesh(MPI_Comm comm, int root, TetMesh& mesh, TetAdjacency& adjacency,
                   bool sharedMemory) {
    int rank = 0;
    MPI_Comm_rank(comm, &rank);
    const bool isRoot = rank == root;
    // Sizes first: points, tets, adjacency's, then per field its association, components,
    // value count and name length.
    std::vector<std::uint64_t> head;
    std::string names;
    if (isRoot) {
        head = {mesh.points.size(), mesh.tets.size(),           adjacency.across.size(),
                adjacency.numFaces, adjacency.numBoundaryFaces, mesh.fields.size()};
        for (const ScalarField& f : mesh.fields) {
            head.push_back(f.association == FieldAssociation::Point ? 0 : 1);
            head.push_back(std::uint64_t(f.components));
            head.push_back(f.values.size());
            head.push_back(f.name.size());
            names += f.name;
        }
    }
    std::uint64_t lengths[2] = {head.size(), names.size()};
    MPI_Bcast(lengths, 2, MPI_UINT64_T, root, comm);
    head.resize(std::size_t(lengths[0]));
    names.resize(std::size_t(lengths[1]));
    MPI_Bcast(head.data(), int(head.size()), MPI_UINT64_T, root, comm);
    broadcastBytes(comm, root, names.data(), names.size());

    // The arrays, sized on every rank: points, tets, adjacency, each field's values.
    std::vector<std::pair<void*, std::size_t>> arrays;
    auto add = [&](auto& v, std::uint64_t n) {
        v.resize(std::size_t(n));
        arrays.emplace_back(v.data(), v.size() * sizeof(v[0]));
    };
    add(mesh.points, head[0]);
    add(mesh.tets, head[1]);
    add(adjacency.across, head[2]);
    adjacency.numFaces = std::size_t(head[3]);
    adjacency.numBoundaryFaces = std::size_t(head[4]);
    if (!isRoot) mesh.fields.assign(std::size_t(head[5]), ScalarField{});
    std::size_t at = 0;
    for (std::size_t k = 0; k < std::size_t(head[5]); ++k) {
        const std::uint64_t* f = &head[6 + 4 * k];
        ScalarField& field = mesh.fields[k];
        if (!isRoot) {
            field.association = f[0] == 0 ? FieldAssociation::Point : FieldAssociation::Cell;
            field.components = int(f[1]);
            field.name = names.substr(at, std::size_t(f[3]));
        }
        at += std::size_t(f[3]);
        add(field.values, f[2]);
    }
    if (!sharedMemory || !oneNode(comm)) {
        for (const auto& [data, bytes] : arrays) broadcastBytes(comm, root, data, bytes);
        return;
    }
    // One node: through one shared buffer, each rank copying at its own pace.
    std::size_t total = 0;
    for (const auto& a : arrays) total += a.second;
    MPI_Comm node = nodeComm(comm);
    {
        SharedWindow window(node, total);
        std::size_t offset = 0;
        if (isRoot)
            for (const auto& [data, bytes] : arrays) {
                if (bytes) std::memcpy(window.data() + offset, data, bytes);
                offset += bytes;
            }
        window.sync();
        if (!isRoot)
            for (const auto& [data, bytes] : arrays) {
                if (bytes) std::memcpy(data, window.data() + offset, bytes);
                offset += bytes;
            }
        window.sync();
    }
    MPI_Comm_free(&node);
}

}  // namespace tetcast::mpi
