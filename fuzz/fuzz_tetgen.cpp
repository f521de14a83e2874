/// @file fuzz_tetgen.cpp
/// @brief TetGen .node/.ele pairs from memory. One input holds both files: the .node text,
/// then a line "@@ele" (kTetGenSeparator), then the .ele text; without the separator the
/// whole input is the .node file, paired with an .ele of one tet (so the node parser is
/// fuzzed on its own too).
#include <string>

#include <tetcast/io/tetgen_files_io.h>

#include "mesh_invariants.h"
#include "tetgen_separator.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace tetcast;
    const std::string in = fuzz::bytes(data, size);
    const auto cut = in.find(fuzz::kTetGenSeparator);
    const std::string node = in.substr(0, cut);
    const std::string ele = cut == std::string::npos
                                ? std::string("1 4 0\n1 1 2 3 4\n")
                                : in.substr(cut + fuzz::kTetGenSeparator.size());
    fuzz::expectTypedErrors([&] {
        TetMesh mesh = readTetGenText(node, ele, "fuzz.node", "fuzz.ele");
        fuzz::checkMesh(mesh, "fuzz.node");
    });
    return 0;
}
