// tetcast partition IN OUT.pvtu --pieces N: splits a grid into N compact, balanced pieces.
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <tetcast/core/error.h>
#include <tetcast/io/mesh_io.h>
#include <tetcast/io/pvtu_io.h>
#include <tetcast/tet/partition.h>

#include "commands.h"

namespace tetcast::cli {

namespace {

struct PartitionOptions {
    std::string input, output, encoding = "appended";
    int pieces = 0, threads = 0;
    bool noCompress = false, quiet = false;
};

void run(const PartitionOptions& o) {
    if (o.output.size() < 5 || o.output.substr(o.output.size() - 5) != ".pvtu")
        fail<ValueError>(o.output, ": the output must be a .pvtu file");
    MeshWriteOptions wo;
    if (o.encoding == "ascii")
        wo.vtuEncoding = VtuEncoding::Ascii;
    else if (o.encoding == "binary")
        wo.vtuEncoding = VtuEncoding::Binary;
    else if (o.encoding == "appended")
        wo.vtuEncoding = VtuEncoding::Appended;
    else
        fail<ValueError>("--encoding: expected ascii, binary or appended, got '", o.encoding, "'");
    wo.compress = !o.noCompress;
    const TetMesh mesh = readMesh(o.input);
    const std::vector<int> owner = partitionTets(mesh, o.pieces, o.threads);
    writePvtu(mesh, owner, o.pieces, o.output, wo);
    if (!o.quiet) {
        std::vector<std::size_t> count(std::size_t(o.pieces), 0);
        for (int p : owner) ++count[std::size_t(p)];
        const auto [lo, hi] = std::minmax_element(count.begin(), count.end());
        std::printf("%s: %zu tets in %d pieces (%zu..%zu tets each)\n", o.output.c_str(),
                    mesh.numTets(), o.pieces, *lo, *hi);
    }
}

}  // namespace

void addPartitionCommand(CLI::App& app) {
    auto o = std::make_shared<PartitionOptions>();
    auto* cmd = app.add_subcommand(
        "partition", "Split a grid into compact, balanced pieces (.pvtu with one .vtu a piece)");
    cmd->add_option("input", o->input, "Input grid (.vtu, .pvtu, .vtk, .node/.ele)")->required();
    cmd->add_option("output", o->output, "Output .pvtu (pieces go to <stem>/<stem>_<k>.vtu)")
        ->required();
    cmd->add_option("--pieces", o->pieces, "Number of pieces")
        ->required()
        ->check(CLI::Range(1, 1 << 20));
    cmd->add_option("--encoding", o->encoding, "Pieces' arrays: ascii, binary or appended");
    cmd->add_flag("--no-compress", o->noCompress, "Do not zlib-compress binary arrays");
    cmd->add_option("--threads", o->threads, "Threads (0 = all cores)");
    cmd->add_flag("--quiet", o->quiet, "No summary");
    cmd->callback([o] { run(*o); });
}

}  // namespace tetcast::cli
