#pragma once
/// @file vdb_example.h
/// @brief Procedural VDB volumes for the demo, the tests and the benchmark.
///
/// @code
///   tetcast::ExampleVdbOptions opts;
///   opts.kind = tetcast::ExampleVdbKind::Smoke;
///   tetcast::writeExampleVdb("smoke.vdb", opts);   // grids "density" and "temperature"
/// @endcode
#include <string>

namespace tetcast {

enum class ExampleVdbKind {
    /// Fog: a smooth blob (density (1 - r^2/R^2)^2 modulated by smooth noise, 0 at r = R),
    /// grids "density" and "temperature" (0..1, hotter at the bottom, fading out with the density).
    Smoke,
    /// Fog: a cloud, grid "density": a dense, slowly varying core (0.75 +- 0.25 of smooth
    /// noise) with a soft edge (smootherstep over `edge`) on a bumpy boundary (the radius
    /// varies by +-8% with the direction).
    Cloud,
    /// Fog: five overlapping Gaussian blobs (grid "density", sigma 0.14-0.24 of the radius,
    /// peaks 0.4-0.8), minus 0.005 and clipped at 0, so the fog ends continuously inside
    /// r < 0.9 (a kink of small slope there) and is smooth everywhere else.
    Blobs,
    /// A level-set sphere "sdf" plus its fog volume "density".
    Sphere,
    /// A level-set torus "sdf" plus its fog volume "density".
    Torus,
};

struct ExampleVdbOptions {
    ExampleVdbKind kind = ExampleVdbKind::Smoke;
    /// Radius of the blob or sphere; the torus has major radius `radius` and minor radius
    /// radius/3. World units.
    double radius = 1.0;
    /// Voxel edge length in world units.
    double voxelSize = 0.05;
    /// Cloud: width of the soft edge in world units.
    double edge = 0.1;
};

/// Parses "smoke", "cloud", "blobs", "sphere" or "torus". @throws ValueError naming the accepted kinds.
ExampleVdbKind parseExampleVdbKind(const std::string& text);

/// Writes a procedural volume to `path` (atomically).
/// @throws ValueError for a non-positive radius, voxel size or cloud edge, or more than about 50M
/// voxels; IoError if the file cannot be written.
void writeExampleVdb(const std::string& path, const ExampleVdbOptions& options = {});

}  // namespace tetcast
