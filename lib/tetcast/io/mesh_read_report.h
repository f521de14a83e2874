#pragma once
/// @file mesh_read_report.h
/// @brief MeshReadReport: what a reader found in a file and what it made of it (the cell types
/// read, the tets made, the Steiner points added) and one line for each thing it left out.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace tetcast {

struct MeshReadReport {
    /// Cells read, by VTK cell type (index = type, 0..127).
    std::array<std::uint64_t, 128> cellsOfType{};
    std::uint64_t tetsMade = 0;
    std::uint64_t steinerPoints = 0;
    /// Lines naming what was skipped or changed ("3 VTK_TRIANGLE cells skipped: not volumes").
    std::vector<std::string> notes;

    /// Adds the counts and notes of another piece.
    void merge(const MeshReadReport& other) {
        for (std::size_t i = 0; i < cellsOfType.size(); ++i) cellsOfType[i] += other.cellsOfType[i];
        tetsMade += other.tetsMade;
        steinerPoints += other.steinerPoints;
        notes.insert(notes.end(), other.notes.begin(), other.notes.end());
    }
};

}  // namespace tetcast
