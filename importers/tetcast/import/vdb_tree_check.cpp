#include <tetcast/import/vdb_tree_check.h>

#include <array>
#include <bitset>
#include <cstring>
#include <map>
#include <vector>

namespace tetcast::detail {
namespace {

// io::COMPRESS_* (openvdb/io/Compression.h).
constexpr std::uint32_t kZip = 0x1, kActiveMask = 0x2, kBlosc = 0x4;
// The per-node flag of io::readCompressedValues: which inactive values and masks follow.
constexpr std::int8_t kOneInactive = 2, kMaskNoInactive = 3, kMaskOneInactive = 4,
                      kMaskTwoInactive = 5, kAllValues = 6;
// Tree_*_5_4_3: the root's children are internal nodes of 32^3, theirs of 16^3, then leaves
// of 8^3 voxels.
constexpr int kLog2Dim[3] = {5, 4, 3};
// blosc 1.x's chunk header (blosc.h): 16 bytes; flag 0x2 is "stored uncompressed".
constexpr std::uint64_t kBloscHeader = 16;
constexpr std::uint8_t kBloscMemcpyed = 0x2;

class TreeWalk {
  public:
    TreeWalk(VdbScanner& s, const VdbTreeSection& t) : mS(s), mT(t) {}

    void run() {
        mS.setLimit(mT.dataPos);
        mS.skip(4, mT.grid + " buffer count");
        mS.skip(mT.valueBytes, mT.grid + " background");
        need(8, "its root node's counts");
        const auto tiles = mS.value<std::uint32_t>("the root's tile count");
        const auto children = mS.value<std::uint32_t>("the root's child count");
        // A tile: its origin, value and active flag; a child at least its origin and masks.
        const std::uint64_t tileBytes = 12 + mT.valueBytes + 1;
        const std::uint64_t childBytes = 12 + 2 * maskBytes(kLog2Dim[0]);
        if (tiles > mS.left() / tileBytes ||
            children > (mS.left() - tiles * tileBytes) / childBytes)
            mS.bad(mT.grid + ": its root node declares " + std::to_string(tiles) + " tiles and " +
                   std::to_string(children) + " children, more than the " +
                   std::to_string(mS.left()) + " bytes of its tree hold");
        // RootNode::readTopology keys its table by the origin as read: a later entry with
        // the same origin replaces the earlier one, whose leaves then have no buffers.
        std::map<std::array<std::int32_t, 3>, std::uint64_t> leavesAt;
        for (std::uint32_t i = 0; i < tiles; ++i) {
            leavesAt[origin()] = 0;
            mS.skip(mT.valueBytes + 1, mT.grid + " root tile");
        }
        for (std::uint32_t i = 0; i < children; ++i) {
            const auto at = origin();
            leavesAt[at] = internalNode(0);
        }
        if (mS.pos() != mT.dataPos)
            mS.bad(mT.grid + ": its tree topology ends before its data offset " +
                   std::to_string(mT.dataPos));

        mS.setLimit(mT.endPos);
        std::uint64_t leaves = 0;
        for (const auto& entry : leavesAt) leaves += entry.second;
        // A leaf's buffer: its value mask, the chunk flag, at least a chunk size or a value.
        if (leaves > mS.left() / (maskBytes(kLog2Dim[2]) + 1))
            mS.bad(mT.grid + ": its topology has " + std::to_string(leaves) +
                   " leaves, more than the " + std::to_string(mS.left()) +
                   " bytes of its voxel data hold");
        for (std::uint64_t i = 0; i < leaves; ++i) {
            const std::uint64_t active = mask(kLog2Dim[2], "a leaf's value mask");
            values(kLog2Dim[2], active);
        }
    }

  private:
    /// Names the grid when the section ends before `bytes` more.
    void need(std::uint64_t bytes, const char* what) const {
        if (bytes > mS.left()) mS.bad(mT.grid + ": truncated in " + what);
    }

    static std::uint64_t maskBytes(int log2) { return (std::uint64_t(1) << (3 * log2)) / 8; }

    std::array<std::int32_t, 3> origin() {
        std::array<std::int32_t, 3> c{};
        need(sizeof(c), "a root entry's origin");
        mS.read(c.data(), sizeof(c), "a root entry's origin");
        return c;
    }

    /// Reads a node mask; returns how many bits are on.
    std::uint64_t mask(int log2, const char* what) {
        std::array<std::uint64_t, 4096 / 8> words{};
        const std::uint64_t bytes = maskBytes(log2);
        need(bytes, what);
        mS.read(words.data(), bytes, what);
        std::uint64_t on = 0;
        for (std::uint64_t w = 0; w < bytes / 8; ++w) on += std::bitset<64>(words[w]).count();
        return on;
    }

    /// An internal node's topology (level 0: 32^3, level 1: 16^3); returns its leaf count.
    std::uint64_t internalNode(int level) {
        const int log2 = kLog2Dim[level];
        const std::uint64_t children = mask(log2, "an internal node's child mask");
        const std::uint64_t active = mask(log2, "an internal node's value mask");
        values(log2, active);
        std::uint64_t leaves = 0;
        for (std::uint64_t i = 0; i < children; ++i) {
            if (level == 0) {
                leaves += internalNode(1);
            } else {
                mS.skip(maskBytes(kLog2Dim[2]), mT.grid + " leaf value mask");
                ++leaves;
            }
        }
        return leaves;
    }

    /// One node's values as io::readCompressedValues reads them.
    void values(int log2, std::uint64_t active) {
        const std::uint64_t n = std::uint64_t(1) << (3 * log2);
        need(1, "a node's compression flag");
        const auto flag = mS.value<std::int8_t>("a node's compression flag");
        if (flag == kOneInactive || flag == kMaskOneInactive || flag == kMaskTwoInactive)
            mS.skip(mT.valueBytes, mT.grid + " inactive value");
        if (flag == kMaskTwoInactive) mS.skip(mT.valueBytes, mT.grid + " inactive value");
        if (flag == kMaskNoInactive || flag == kMaskOneInactive || flag == kMaskTwoInactive)
            mS.skip(maskBytes(log2), mT.grid + " selection mask");
        const std::uint64_t count =
            (mT.compression & kActiveMask) && flag != kAllValues ? active : n;
        if (mT.half && count == 0) return;  // the half-float reader reads nothing then
        const std::uint64_t bytes = count * (mT.half ? 2 : mT.valueBytes);
        if (!(mT.compression & (kBlosc | kZip))) {
            mS.skip(bytes, mT.grid + " node values");
            return;
        }
        need(8, "a chunk size");
        const auto chunk = mS.value<std::int64_t>("a chunk size");
        if (chunk <= 0) {
            // Stored uncompressed: OpenVDB reads -chunk bytes into a buffer of `bytes`.
            const std::uint64_t raw = 0 - std::uint64_t(chunk);
            if (raw != bytes)
                mS.bad(mT.grid + ": an uncompressed chunk of " + std::to_string(raw) +
                       " bytes where the node holds " + std::to_string(bytes));
            mS.skip(raw, mT.grid + " node values");
            return;
        }
        if (std::uint64_t(chunk) > mS.left())
            mS.bad(mT.grid + ": a compressed chunk of " + std::to_string(chunk) +
                   " bytes, more than the " + std::to_string(mS.left()) + " left");
        if (mT.compression & kBlosc)
            bloscChunk(std::uint64_t(chunk), bytes);
        else
            mS.skip(std::uint64_t(chunk), mT.grid + " node values");
    }

    /// blosc 1.x decompresses by the sizes and block offsets in the chunk's own header, not
    /// by the chunk's length: they must agree with the chunk and the node.
    void bloscChunk(std::uint64_t chunk, std::uint64_t bytes) {
        const std::uint64_t start = mS.pos();
        if (chunk < kBloscHeader) mS.bad(mT.grid + ": a blosc chunk shorter than its header");
        std::array<std::uint8_t, kBloscHeader> h{};
        need(h.size(), "a blosc header");
        mS.read(h.data(), h.size(), "a blosc header");
        std::uint32_t nbytes = 0, blocksize = 0, cbytes = 0;
        std::memcpy(&nbytes, &h[4], 4);
        std::memcpy(&blocksize, &h[8], 4);
        std::memcpy(&cbytes, &h[12], 4);
        if (nbytes != bytes || cbytes != chunk ||
            (nbytes > 0 && (blocksize == 0 || blocksize > nbytes)))
            mS.bad(mT.grid + ": a blosc chunk's header says " + std::to_string(nbytes) +
                   " bytes compressed to " + std::to_string(cbytes) + " in blocks of " +
                   std::to_string(blocksize) + "; the node needs " + std::to_string(bytes) +
                   " bytes from a chunk of " + std::to_string(chunk));
        if (h[2] & kBloscMemcpyed) {
            if (kBloscHeader + nbytes > chunk)
                mS.bad(mT.grid + ": a blosc chunk shorter than its stored bytes");
        } else if (nbytes > 0) {
            const std::uint64_t blocks = (nbytes + blocksize - 1) / blocksize;
            if (kBloscHeader + 4 * blocks > chunk)
                mS.bad(mT.grid + ": a blosc chunk too short for its block offsets");
            for (std::uint64_t b = 0; b < blocks; ++b)
                if (mS.value<std::uint32_t>("a blosc block offset") >= chunk)
                    mS.bad(mT.grid + ": a blosc block offset past its chunk");
        }
        mS.seek(start + chunk);
    }

    VdbScanner& mS;
    const VdbTreeSection& mT;
};

}  // namespace

void checkVdbTree(VdbScanner& s, const VdbTreeSection& tree) {
    TreeWalk(s, tree).run();
}

}  // namespace tetcast::detail
