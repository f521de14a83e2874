#include <tetcast/mpi/distributed_render.h>

#include <algorithm>
#include <climits>

#include <tetcast/core/error.h>
#include <tetcast/core/memory.h>
#include <tetcast/io/pvtu_io.h>
#include <tetcast/mpi/collective.h>
#include <tetcast/mpi/detail/rank_totals.h>
#include <tetcast/render/fragment.h>
#include <tetcast/render/prepare_mesh.h>
#include <tetcast/tet/generators.h>

namespace tetcast::mpi {

std::vector<int> piecesOfRank(int numPieces, int rank, int ranks) {
    std::vector<int> out;
    const int b = int(std::int64_t(rank) * numPieces / ranks);
    const int e = int(std::int64_t(rank + 1) * numPieces / ranks);
    for (int k = b; k < e; ++k) out.push_back(k);
    return out;
}

void loadRankPieces(MPI_Comm comm, RankPieces& rp, const std::string& pvtu, int threads) {
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    // Every rank reads the .pvtu's list (small); each agrees before anything else happens.
    if (rp.path == pvtu && (rp.renderer || rp.pieces.empty()) && rp.numPieces > 0) return;
    rp = RankPieces{};
    const double t0 = MPI_Wtime();
    together(comm, [&] {
        rp.numPieces = int(pvtuPieceFiles(pvtu).size());
        rp.pieces = piecesOfRank(rp.numPieces, rank, size);
        if (rp.pieces.empty()) return;
        rp.mesh = readPvtuPieces(pvtu, rp.pieces);
        PrepareOptions po;
        po.name = pvtu + " pieces " + std::to_string(rp.pieces.front()) + "-" +
                  std::to_string(rp.pieces.back());
        po.threads = threads;
        rp.renderer = prepareMesh(rp.mesh, po).renderer;
    });
    rp.path = pvtu;
    rp.loadSeconds = MPI_Wtime() - t0;
}

nlohmann::json DistributedStats::toJson() const {
    nlohmann::json j = render.toJson();
    j["fragments"] = fragments;
    j["fragment_bytes_sent"] = bytesSent;
    j["fragment_bytes_received"] = bytesReceived;
    j["render_seconds"] = renderSeconds;
    j["exchange_seconds"] = exchangeSeconds;
    j["composite_seconds"] = compositeSeconds;
    j["gather_seconds"] = gatherSeconds;
    j["frame_seconds"] = frameSeconds;
    j["peak_rss_bytes"] = peakRssBytes;
    j["nan_pixels"] = nanPixels;
    return j;
}

namespace {
// Rows [rowStart(r), rowStart(r + 1)) belong to rank r.
int rowStart(int r, int ranks, int height) {
    return int(std::int64_t(r) * height / ranks);
}

MPI_Datatype fragmentType() {
    static MPI_Datatype t = [] {
        MPI_Datatype d;
        MPI_Type_contiguous(int(sizeof(Fragment)), MPI_BYTE, &d);
        MPI_Type_commit(&d);
        return d;
    }();
    return t;
}

}  // namespace

Image renderDistributed(MPI_Comm comm, RankPieces& rp, const RenderSettings& s,
                        DistributedStats* mineOut, nlohmann::json* perRank,
                        nlohmann::json* summed) {
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    DistributedStats st;
    const double t0 = MPI_Wtime();
    const int W = s.width, H = s.height;

    // 1. This rank's fragments, sorted by destination band (the walk's order within each).
    std::vector<Fragment> frags;
    together(comm, [&] {
        if (W < 1 || H < 1) fail<ValueError>("image size ", W, "x", H, " is not positive");
        if (rp.renderer) frags = rp.renderer->renderFragments(s, &st.render);
        if (frags.size() > std::size_t(INT_MAX))
            fail<ValueError>(frags.size(), " fragments on one rank: more than MPI counts hold");
    });
    st.fragments = frags.size();
    const double t1 = MPI_Wtime();

    // 2. Exchange: each fragment to the owner of its pixel's row.
    std::vector<int> sendCounts(std::size_t(size), 0), recvCounts(std::size_t(size), 0);
    std::vector<int> owner(static_cast<std::size_t>(H));
    for (int r = 0; r < size; ++r)
        for (int y = rowStart(r, size, H); y < rowStart(r + 1, size, H); ++y)
            owner[std::size_t(y)] = r;
    for (const Fragment& f : frags) ++sendCounts[std::size_t(owner[f.pixel / std::uint32_t(W)])];
    std::vector<int> sendDispl(std::size_t(size), 0), recvDispl(std::size_t(size), 0);
    for (int r = 1; r < size; ++r)
        sendDispl[std::size_t(r)] = sendDispl[std::size_t(r - 1)] + sendCounts[std::size_t(r - 1)];
    std::vector<Fragment> sendBuf(frags.size());
    {
        std::vector<int> cursor = sendDispl;
        for (const Fragment& f : frags)
            sendBuf[std::size_t(cursor[std::size_t(owner[f.pixel / std::uint32_t(W)])]++)] = f;
    }
    std::vector<Fragment>().swap(frags);
    MPI_Alltoall(sendCounts.data(), 1, MPI_INT, recvCounts.data(), 1, MPI_INT, comm);
    std::int64_t totalRecv = 0;
    for (int r = 0; r < size; ++r) {
        recvDispl[std::size_t(r)] = int(std::min<std::int64_t>(totalRecv, INT_MAX));
        totalRecv += recvCounts[std::size_t(r)];
    }
    together(comm, [&] {
        if (totalRecv > INT_MAX)
            fail<ValueError>(totalRecv, " fragments for one band: more than MPI counts hold");
    });
    std::vector<Fragment> recvBuf(static_cast<std::size_t>(totalRecv));
    MPI_Alltoallv(sendBuf.data(), sendCounts.data(), sendDispl.data(), fragmentType(),
                  recvBuf.data(), recvCounts.data(), recvDispl.data(), fragmentType(), comm);
    for (int r = 0; r < size; ++r) {
        if (r == rank) continue;
        st.bytesSent += std::uint64_t(sendCounts[std::size_t(r)]) * sizeof(Fragment);
        st.bytesReceived += std::uint64_t(recvCounts[std::size_t(r)]) * sizeof(Fragment);
    }
    std::vector<Fragment>().swap(sendBuf);
    const double t2 = MPI_Wtime();

    // 3. Composite this band (received in rank order: the stable sort keeps it on ties).
    const int y0 = rowStart(rank, size, H), y1 = rowStart(rank + 1, size, H);
    std::vector<float> band(std::size_t(y1 - y0) * std::size_t(W) * 4);
    st.nanPixels = compositeFragments(recvBuf, std::uint64_t(y0) * std::uint64_t(W),
                                      std::uint64_t(y1 - y0) * std::uint64_t(W), band.data());
    std::vector<Fragment>().swap(recvBuf);
    const double t3 = MPI_Wtime();

    // 4. Gather the bands on rank 0.
    Image image;
    std::vector<int> counts(static_cast<std::size_t>(size)), displs(static_cast<std::size_t>(size));
    for (int r = 0; r < size; ++r) {
        const std::int64_t a = std::int64_t(rowStart(r, size, H)) * W * 4;
        const std::int64_t b = std::int64_t(rowStart(r + 1, size, H)) * W * 4;
        counts[std::size_t(r)] = int(b - a);
        displs[std::size_t(r)] = int(a);
    }
    together(comm, [&] {
        if (std::int64_t(W) * H * 4 > INT_MAX)
            fail<ValueError>("image ", W, "x", H, " is too large to gather with MPI counts");
    });
    if (rank == 0) image = Image(W, H);
    MPI_Gatherv(band.data(), int(band.size()), MPI_FLOAT, rank == 0 ? image.rgba.data() : nullptr,
                counts.data(), displs.data(), MPI_FLOAT, 0, comm);
    const double t4 = MPI_Wtime();

    st.renderSeconds = t1 - t0;
    st.exchangeSeconds = t2 - t1;
    st.compositeSeconds = t3 - t2;
    st.gatherSeconds = t4 - t3;
    st.frameSeconds = t4 - t0;
    st.peakRssBytes = peakRssBytes();
    if (st.render.method.empty()) st.render.method = methodName(s.options.method);
    const std::vector<std::string> all = gatherToRoot(comm, st.toJson().dump());
    if (rank == 0) {
        auto [ranks, sum] =
            detail::totalRankStats(all,
                                   {{"rays", "rays"},
                                    {"crossings", "crossings"},
                                    {"lost_rays", "lost_rays"},
                                    {"nan_pixels", "nan_pixels"},
                                    {"fragments", "fragments"},
                                    {"fragment_bytes_sent", "fragment_bytes_exchanged"}},
                                   {{"peak_rss_bytes", "peak_rss_bytes_max"}},
                                   {{"frame_seconds", "frame_seconds"},
                                    {"render_seconds", "render_seconds_max"},
                                    {"exchange_seconds", "exchange_seconds_max"},
                                    {"composite_seconds", "composite_seconds_max"},
                                    {"gather_seconds", "gather_seconds_max"}});
        sum["ranks"] = size;
        sum["pieces"] = rp.numPieces;
        const double frame = sum["frame_seconds"].get<double>();
        const double render = sum["render_seconds_max"].get<double>();
        const auto crossings = sum["crossings"].get<std::uint64_t>();
        // Compositing's share: what the slowest rank spent past its own walk.
        sum["compositing_share"] = frame > 0 ? (frame - render) / frame : 0.0;
        sum["method"] = ranks.empty() ? "" : ranks[0]["method"];
        sum["integrator"] = s.options.integrator.toString();
        sum["setup_seconds"] = 0.0;
        sum["cast_seconds"] = frame;
        sum["crossings_per_second"] = frame > 0 ? double(crossings) / frame : 0.0;
        if (perRank) *perRank = ranks;
        if (summed) *summed = sum;
    }
    if (mineOut) *mineOut = st;
    return image;
}

}  // namespace tetcast::mpi
