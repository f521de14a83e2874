#include <tetcast/mpi/image_space_render.h>

#include <algorithm>
#include <climits>
#include <cstring>
#include <fstream>

#include <unistd.h>

#include <tetcast/core/error.h>
#include <tetcast/core/memory.h>
#include <tetcast/io/pvtu_io.h>
#include <tetcast/mpi/collective.h>
#include <tetcast/mpi/detail/rank_totals.h>
#include <tetcast/mpi/shared_window.h>

namespace tetcast::mpi {

nlohmann::json ImageSpaceStats::toJson() const {
    nlohmann::json j = render.toJson();
    j["tiles"] = tiles;
    j["pixel_bytes_sent"] = bytesSent;
    j["render_seconds"] = renderSeconds;
    j["gather_seconds"] = gatherSeconds;
    j["frame_seconds"] = frameSeconds;
    j["peak_rss_bytes"] = peakRssBytes;
    return j;
}

namespace {

// Calls f(offset, count) for each row run of pixels of tiles [b, e): offset into the image's
// pixels, count pixels, row by row of each tile.
template <class F>
void forTilePixels(std::int64_t b, std::int64_t e, int tile, int width, int height, F&& f) {
    const std::int64_t tilesX = (width + tile - 1) / tile;
    for (std::int64_t t = b; t < e; ++t) {
        const int x0 = int(t % tilesX) * tile, y0 = int(t / tilesX) * tile;
        const int x1 = std::min(width, x0 + tile), y1 = std::min(height, y0 + tile);
        for (int y = y0; y < y1; ++y)
            f(std::size_t(y) * std::size_t(width) + std::size_t(x0), std::size_t(x1 - x0));
    }
}

// The image's channels in a fixed order: RGBA (4 floats a pixel), then each extra (1).
std::size_t floatsPerPixel(const Image& img) {
    return 4 + img.extra.size();
}

void pack(const Image& img, std::int64_t b, std::int64_t e, int tile, std::vector<float>& out) {
    forTilePixels(b, e, tile, img.width, img.height, [&](std::size_t at, std::size_t n) {
        out.insert(out.end(), img.rgba.begin() + std::ptrdiff_t(4 * at),
                   img.rgba.begin() + std::ptrdiff_t(4 * (at + n)));
        for (const auto& [name, channel] : img.extra)
            out.insert(out.end(), channel.begin() + std::ptrdiff_t(at),
                       channel.begin() + std::ptrdiff_t(at + n));
    });
}

const float* unpack(Image& img, std::int64_t b, std::int64_t e, int tile, const float* in) {
    forTilePixels(b, e, tile, img.width, img.height, [&](std::size_t at, std::size_t n) {
        std::memcpy(&img.rgba[4 * at], in, 4 * n * sizeof(float));
        in += 4 * n;
        for (auto& [name, channel] : img.extra) {
            std::memcpy(&channel[at], in, n * sizeof(float));
            in += n;
        }
    });
    return in;
}

// Several nodes: rank 0 gathers the others' tiles, their ranges, then the ranges' pixels.
void gatherTiles(MPI_Comm comm, Image& img,
                 const std::vector<std::pair<std::int64_t, std::int64_t>>& taken, int tile,
                 std::uint64_t& bytesSent) {
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    std::vector<std::int64_t> ranges;
    std::vector<float> pixels;
    for (const auto& [b, e] : taken) {
        if (rank == 0) continue;
        ranges.push_back(b);
        ranges.push_back(e);
        pack(img, b, e, tile, pixels);
    }
    bytesSent = pixels.size() * sizeof(float);
    const int nr = int(ranges.size()), np = int(pixels.size());
    std::vector<int> rangeCounts(std::size_t(size), 0), pixelCounts(std::size_t(size), 0);
    MPI_Gather(&nr, 1, MPI_INT, rangeCounts.data(), 1, MPI_INT, 0, comm);
    MPI_Gather(&np, 1, MPI_INT, pixelCounts.data(), 1, MPI_INT, 0, comm);
    std::vector<int> rangeDispl(std::size_t(size), 0), pixelDispl(std::size_t(size), 0);
    for (int r = 1; r < size; ++r) {
        rangeDispl[std::size_t(r)] =
            rangeDispl[std::size_t(r - 1)] + rangeCounts[std::size_t(r - 1)];
        pixelDispl[std::size_t(r)] =
            pixelDispl[std::size_t(r - 1)] + pixelCounts[std::size_t(r - 1)];
    }
    std::vector<std::int64_t> allRanges(
        rank == 0 ? std::size_t(rangeDispl.back() + rangeCounts.back()) : 0);
    std::vector<float> allPixels(rank == 0 ? std::size_t(pixelDispl.back() + pixelCounts.back())
                                           : 0);
    MPI_Gatherv(ranges.data(), nr, MPI_INT64_T, allRanges.data(), rangeCounts.data(),
                rangeDispl.data(), MPI_INT64_T, 0, comm);
    MPI_Gatherv(pixels.data(), np, MPI_FLOAT, allPixels.data(), pixelCounts.data(),
                pixelDispl.data(), MPI_FLOAT, 0, comm);
    if (rank == 0) {
        const float* in = allPixels.data();
        for (std::size_t i = 0; i + 1 < allRanges.size(); i += 2)
            in = unpack(img, allRanges[i], allRanges[i + 1], tile, in);
        if (in != allPixels.data() + allPixels.size())
            fail<Error>("image-space gather: ", allPixels.size(), " floats for ",
                        allRanges.size() / 2, " ranges of ", floatsPerPixel(img), "-channel tiles");
    } else {
        img = Image();
    }
}

}  // namespace

Image renderImageSpace(MPI_Comm comm, Renderer& renderer, TileDealer& dealer,
                       const RenderSettings& settings, ImageSpaceStats* mineOut,
                       nlohmann::json* perRank, nlohmann::json* summed) {
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    ImageSpaceStats st;
    dealer.reset();
    const double t0 = MPI_Wtime();
    RenderSettings s = settings;
    s.takeTiles = [&dealer](std::int64_t n, std::int64_t& b, std::int64_t& e) {
        return dealer.take(n, b, e);
    };
    Image img;
    together(comm, [&] {
        if (std::int64_t(s.width) * s.height * (4 + 2) > INT_MAX)
            fail<ValueError>("image ", s.width, "x", s.height,
                             " is too large to gather with MPI counts");
        img = renderer.render(s, &st.render);
    });
    const double t1 = MPI_Wtime();

    const auto taken = dealer.taken();
    const int tile = st.render.tile;
    for (const auto& [b, e] : taken) st.tiles += std::uint64_t(e - b);
    if (dealer.nodes() == 1) {
        // One node: every rank copies its tiles into one shared image, rank 0 takes it.
        const std::size_t npix = std::size_t(s.width) * std::size_t(s.height);
        const std::size_t channels = floatsPerPixel(img);
        {
            SharedWindow window(dealer.nodeComm(), npix * channels * sizeof(float));
            auto* shared = reinterpret_cast<float*>(window.data());
            for (const auto& [b, e] : taken)
                forTilePixels(
                    b, e, tile, img.width, img.height, [&](std::size_t at, std::size_t n) {
                        std::memcpy(shared + 4 * at, &img.rgba[4 * at], 4 * n * sizeof(float));
                        float* plane = shared + 4 * npix;
                        for (const auto& [name, channel] : img.extra) {
                            std::memcpy(plane + at, &channel[at], n * sizeof(float));
                            plane += npix;
                        }
                        if (rank != 0) st.bytesSent += channels * n * sizeof(float);
                    });
            window.sync();
            if (rank == 0) {
                std::memcpy(img.rgba.data(), shared, 4 * npix * sizeof(float));
                const float* plane = shared + 4 * npix;
                for (auto& [name, channel] : img.extra) {
                    std::memcpy(channel.data(), plane, npix * sizeof(float));
                    plane += npix;
                }
            }
            window.sync();
        }
        if (rank != 0) img = Image();
    } else {
        gatherTiles(comm, img, taken, tile, st.bytesSent);
    }
    const double t2 = MPI_Wtime();

    st.renderSeconds = t1 - t0;
    st.gatherSeconds = t2 - t1;
    st.frameSeconds = t2 - t0;
    st.peakRssBytes = peakRssBytes();
    const std::vector<std::string> all = gatherToRoot(comm, st.toJson().dump());
    if (rank == 0) {
        auto [ranks, sum] = detail::totalRankStats(all,
                                                   {{"rays", "rays"},
                                                    {"crossings", "crossings"},
                                                    {"lost_rays", "lost_rays"},
                                                    {"nan_pixels", "nan_pixels"},
                                                    {"entries", "entries"},
                                                    {"degenerate_exits", "degenerate_exits"},
                                                    {"tiles", "tiles"},
                                                    {"pixel_bytes_sent", "pixel_bytes_gathered"}},
                                                   {{"peak_rss_bytes", "peak_rss_bytes_max"}},
                                                   {{"frame_seconds", "frame_seconds"},
                                                    {"render_seconds", "render_seconds_max"},
                                                    {"gather_seconds", "gather_seconds_max"},
                                                    {"setup_seconds", "setup_seconds"}});
        sum["ranks"] = size;
        const double frame = sum["frame_seconds"].get<double>();
        const double render = sum["render_seconds_max"].get<double>();
        const double setup = sum["setup_seconds"].get<double>();
        const auto crossings = sum["crossings"].get<std::uint64_t>();
        // The distribution's share: what the slowest rank spent past its own render.
        sum["compositing_share"] = frame > 0 ? (frame - render) / frame : 0.0;
        sum["method"] = ranks.empty() ? "" : ranks[0]["method"];
        sum["integrator"] = s.options.integrator.toString();
        sum["tile"] = tile;
        sum["cast_seconds"] = frame - setup;
        sum["crossings_per_second"] = frame > 0 ? double(crossings) / frame : 0.0;
        if (perRank) *perRank = ranks;
        if (summed) *summed = sum;
    }
    if (mineOut) *mineOut = st;
    return img;
}

std::uint64_t gridPeakBytes(std::uint64_t tets, std::uint64_t points) {
    return 64 * tets + 48 * points;
}

namespace {

// The first NumberOfCells / NumberOfPoints attribute values of a VTK XML file's header.
std::pair<std::uint64_t, std::uint64_t> vtuHeaderSize(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::string head(1 << 16, '\0');
    in.read(head.data(), std::streamsize(head.size()));
    head.resize(std::size_t(in.gcount()));
    auto number = [&](const char* key) -> std::uint64_t {
        const std::string k = std::string(key) + "=\"";
        std::uint64_t sum = 0;
        // A .vtu may hold several <Piece>s: their counts add up.
        for (std::size_t at = head.find(k); at != std::string::npos; at = head.find(k, at + 1))
            sum += std::strtoull(head.c_str() + at + k.size(), nullptr, 10);
        return sum;
    };
    return {number("NumberOfCells"), number("NumberOfPoints")};
}

}  // namespace

std::pair<std::uint64_t, std::uint64_t> gridSizeFromHeaders(const std::string& path) {
    const bool pvtu = path.size() >= 5 && path.compare(path.size() - 5, 5, ".pvtu") == 0;
    if (!pvtu) return vtuHeaderSize(path);
    std::pair<std::uint64_t, std::uint64_t> total{0, 0};
    try {
        for (const std::string& piece : pvtuPieceFiles(path)) {
            const auto [cells, points] = vtuHeaderSize(piece);
            total.first += cells;
            total.second += points;
        }
    } catch (const Error&) {
        // The load reports a bad .pvtu, with the file and the problem.
    }
    return total;
}

bool everyRankHolds(MPI_Comm comm, std::uint64_t gridBytes) {
    MPI_Comm node = MPI_COMM_NULL;
    MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
    int nodeRanks = 1;
    MPI_Comm_size(node, &nodeRanks);
    MPI_Comm_free(&node);
    const long pages = sysconf(_SC_PHYS_PAGES), pageSize = sysconf(_SC_PAGESIZE);
    const double memory = pages > 0 && pageSize > 0 ? double(pages) * double(pageSize) : 0.0;
    int holds = double(nodeRanks) * double(gridBytes) <= 0.25 * memory ? 1 : 0;
    int all = 0;
    MPI_Allreduce(&holds, &all, 1, MPI_INT, MPI_MIN, comm);
    return all == 1;
}

}  // namespace tetcast::mpi
