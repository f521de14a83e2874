#pragma once
/// @file vdb_tree_check.h
/// @brief Walks a float or double grid's tree in a .vdb file, its topology and then its voxel
/// buffers, as OpenVDB 10 reads them, with every count checked against the bytes of its
/// section. Internal to tetcast::vdb (vdb_header_check.cpp calls it); not installed.
///
/// OpenVDB's tree readers trust the counts inside the tree: the root node's tile and child
/// counts (it allocates a 32^3 node per child before reading it) and each node's chunk size
/// (it allocates the compressed chunk before reading it, and reads an "uncompressed" chunk of
/// any size into the node's buffer). A lying count makes it allocate gigabytes or write past
/// the buffer. This walk reads the same fields first and refuses such a file.
#include <cstdint>
#include <string>

#include <tetcast/import/vdb_scanner.h>

namespace tetcast::detail {

/// One grid's tree as its descriptor and header place it.
struct VdbTreeSection {
    std::string grid;               ///< names the grid in messages: "grid 1 ('density')"
    std::uint32_t compression = 0;  ///< the grid's io::COMPRESS_* flags
    std::uint32_t valueBytes = 4;   ///< 4 (float) or 8 (double)
    bool half = false;              ///< saved as half floats (type name suffix _HalfFloat)
    std::uint64_t dataPos = 0;      ///< the descriptor's block offset: where the buffers start
    std::uint64_t endPos = 0;       ///< the descriptor's end offset
};

/// Walks the tree of a Tree_float_5_4_3 or Tree_double_5_4_3 grid (format version >= 222);
/// the scanner stands at the tree, just after the grid's transform.
/// @throws IoError naming the file, the grid, the field and the byte.
void checkVdbTree(VdbScanner& s, const VdbTreeSection& tree);

}  // namespace tetcast::detail
