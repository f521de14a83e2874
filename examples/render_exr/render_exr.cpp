// render_exr.cpp: the library's main use in one file: make a tet grid, render it, write an EXR.
//
// A 16^3 box grid over [-1,1]^3 carries the field f = x. The transfer function colours it from
// blue (f = -1) to orange (f = 1) at a constant extinction of 2 per unit length, so every ray
// that crosses the box along the view axis has alpha 1 - exp(-2 * 2) exactly: the program checks
// that in the image it wrote, and prints "render ok".
//
// Build (in the tetcast tree): the target `tetcast_example_render_exr`; it links
// tetcast::render. Run: `tetcast_example_render_exr [out.exr]` (default: render_exr.exr).
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

#include <tetcast/render/exr_attributes.h>
#include <tetcast/render/exr_io.h>
#include <tetcast/render/prepare_mesh.h>
#include <tetcast/tet/generators.h>

int main(int argc, char** argv) {
    using namespace tetcast;
    const std::string out = argc > 1 ? argv[1] : "render_exr.exr";
    try {
        // 1. A grid and a field. TetMesh is plain arrays: points, tets (four vertex ids each)
        //    and named fields. readMesh() (<tetcast/io/mesh_io.h>) loads .vtu/.vtk/.node files.
        TetMesh mesh = makeBoxGrid(16, 16, 16, {-1, -1, -1}, {1, 1, 1}, CubeSplit::Six);
        addPointField(mesh, "f", [](const Vec3d& p) { return p.x; });

        // 2. Prepare it once after loading, as `tetcast render` does: validate (errors name the
        //    element), put it in Morton order (the walk's locality), build the renderer.
        PrepareOptions po;
        po.name = "box grid";
        const PreparedMesh prepared = prepareMesh(mesh, po);

        // 3. The frame: an orthographic camera looking down -z, 128 x 128 pixels, and a
        //    transfer function of control points (value, r, g, b, extinction).
        RenderSettings settings;
        settings.camera.eye = {0, 0, 4};
        settings.camera.target = {0, 0, 0};
        settings.camera.up = {0, 1, 0};
        settings.camera.orthographic = true;
        settings.camera.orthoHeight = 3.0;
        settings.width = settings.height = 128;
        settings.field = "f";
        settings.transferFunction = TransferFunction(
            {-1.0, 1.0}, {TfSample{0.1, 0.3, 1.0, 2.0}, TfSample{1.0, 0.5, 0.1, 2.0}});

        // 4. Render (the default method, lanes, and the exact integrator) and write the EXR
        //    (float R, G, B, A premultiplied; the file appears complete or not at all) with the
        //    header `tetcast render` writes (camera, method, isa, ...).
        RenderStats stats;
        const Image image = prepared.renderer->render(settings, &stats);
        auto attributes = exrAttributes(settings, stats);
        attributes["tetcast:example"] = "render_exr";
        writeExr(out, image, attributes);
        std::printf("%s: %dx%d, %llu crossings, %llu lost rays, method %s\n", out.c_str(),
                    image.width, image.height, (unsigned long long)stats.crossings,
                    (unsigned long long)stats.lostRays, stats.method.c_str());

        // 5. Check the file: the box covers the middle 2/3 of the view; its rays have a chord
        //    of 2 at extinction 2, so alpha = 1 - exp(-4); outside it alpha is 0.
        const Image back = readExr(out);
        const double expected = -std::expm1(-4.0);
        double worst = 0;
        for (int j = 0; j < back.height; ++j)
            for (int i = 0; i < back.width; ++i) {
                const double x = (2.0 * (i + 0.5) / back.width - 1.0) * 1.5;
                const double y = (1.0 - 2.0 * (j + 0.5) / back.height) * 1.5;
                if (std::abs(std::abs(x) - 1) < 0.02 || std::abs(std::abs(y) - 1) < 0.02)
                    continue;  // rays along the box's side faces: either limit is right
                const double want = (std::abs(x) < 1 && std::abs(y) < 1) ? expected : 0.0;
                worst = std::fmax(worst, std::abs(back.pixel(i, j)[3] - want));
            }
        const bool ok = stats.lostRays == 0 && worst < 1e-6;
        std::printf("alpha within %.2g of 1 - exp(-4) on the box, 0 outside: render %s\n", worst,
                    ok ? "ok" : "WRONG");
        return ok ? 0 : 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "render_exr: %s\n", e.what());
        return 1;
    }
}
