#pragma once
/// @file vdb_header_check.h
/// @brief Checks a .vdb file's header, file metadata, grid descriptors and each grid's
/// metadata against the file's size before OpenVDB reads it.
///
/// OpenVDB allocates whatever a length field says (a string of 2^32-1 bytes for a name
/// length of -1, a descriptor count of 2^31) before it notices the file is shorter. This
/// check reads the same fields with bounds: every string, count and offset must fit in the
/// bytes left. It reads no tree data (the topology and voxel buffers are OpenVDB's).
#include <string>

namespace tetcast {

/// @throws IoError naming the file, the field and the problem.
void checkVdbFileLayout(const std::string& path);

}  // namespace tetcast
