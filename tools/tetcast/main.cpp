// tetcast: convert surfaces and VDB volumes to tet grids, inspect them, render them to EXR.
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include <tetcast/core/error.h>
#include <tetcast/core/memory.h>
#include <tetcast/core/version.h>
#include <tetcast/render/isa.h>

#include "commands.h"

namespace tetcast::cli {
int gExitCode = 0;
}

int main(int argc, char** argv) {
    tetcast::reuseFreedMemory();
    CLI::App app{"tetcast: volume rendering of tetrahedral grids"};
    app.set_version_flag("--version", [] {
        std::string supported;
        for (auto l : {tetcast::IsaLevel::Sse4, tetcast::IsaLevel::Avx2, tetcast::IsaLevel::Avx512})
            if (tetcast::isaSupported(l))
                supported += std::string(supported.empty() ? "" : " ") + tetcast::isaName(l);
        return std::string("tetcast ") + tetcast::kVersion +
               "\nkernels: " + tetcast::isaName(tetcast::activeIsa()) +
               " (this CPU and build: " + supported +
               (tetcast::isaNativeBuild() ? "; TETCAST_NATIVE build)" : "; portable build)");
    });
    // Before or after the subcommand (fallthrough); overrides TETCAST_ISA.
    app.add_option_function<std::string>(
           "--isa", [](const std::string& level) { tetcast::forceIsa(tetcast::parseIsa(level)); },
           "Run the render kernels at this instruction-set level: sse4, avx2 or avx512 (default: "
           "$TETCAST_ISA, else the best this CPU has)")
        ->type_name("LEVEL")
        ->trigger_on_parse();  // before --version reads the level
    app.fallthrough();
    app.require_subcommand(1);
    tetcast::cli::addInfoCommand(app);
    tetcast::cli::addRenderCommand(app);
    tetcast::cli::addBenchCommand(app);
    tetcast::cli::addPartitionCommand(app);
#ifdef TETCAST_HAVE_MESH2TET
    tetcast::cli::addMesh2TetCommand(app);
#endif
#ifdef TETCAST_HAVE_VDB2TET
    tetcast::cli::addVdb2TetCommand(app);
    tetcast::cli::addExampleVdbCommand(app);
#endif
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::fprintf(stderr, "tetcast: %s\n", e.what());
        return 2;
    } catch (const tetcast::InterruptedError& e) {
        std::fprintf(stderr, "tetcast: %s\n", e.what());
        return 130;  // as a shell reports SIGINT
    } catch (const std::exception& e) {
        std::fprintf(stderr, "tetcast: %s\n", e.what());
        return 1;
    }
    return tetcast::cli::gExitCode;
}
