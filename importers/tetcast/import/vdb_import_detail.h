#pragma once
// Internal to tetcast::vdb (not installed): what the dispatcher (vdb_import.cpp) shares with
// the conversions it calls (voxel_split.cpp, surface_region_mesh.cpp): the selected region,
// per-thread samplers, progress and vertex sampling.
#include <algorithm>
#include <functional>
#include <string>
#include <vector>

#include <tetcast/import/vdb_import.h>
#include <tetcast/import/vdb_volume.h>
#include <tetcast/tet/tet_mesh.h>

namespace tetcast::vdb_detail {

/// Reports monotone progress, at most every half percent.
class Progress {
  public:
    explicit Progress(const std::function<void(double)>& f) : mF(f) {}
    void operator()(double p);

  private:
    const std::function<void(double)>& mF;
    double mLast = -1.0;
};

double tetVolume(const TetMesh& m, const Tet& t);

/// The slot of the calling worker in a per-thread array of `n`.
int workerSlot(int n);

/// The region a grid selects: value < iso (level sets) or value > iso (fog).
struct Region {
    bool insideBelow = false;
    double iso = 0.0;        ///< The user's threshold (voxel mode counts voxels against it).
    double meshedIso = 0.0;  ///< Where the boundary surface is extracted.
};

/// @throws ValueError for an iso value or cutoff that selects nothing or an unbounded region.
Region selectRegion(const VdbScalarGrid& grid, const VdbToTetOptions& o);

/// Samplers of several grids, one set per worker thread.
class SamplerBank {
  public:
    SamplerBank(const std::vector<const VdbScalarGrid*>& grids, int threads);
    int threads() const { return mThreads; }
    VdbSampler& at(int thread, std::size_t grid) { return mSamplers[std::size_t(thread)][grid]; }

  private:
    int mThreads;
    std::vector<std::vector<VdbSampler>> mSamplers;
};

/// The point field name of a grid ("grid" for an unnamed one).
std::string fieldName(const VdbScalarGrid& g);

/// Samples every grid at the vertices as point fields: the voxel's own value where a vertex is
/// a lattice point of that grid, trilinear (world space) elsewhere.
void sampleFields(TetMesh& mesh, const std::vector<const VdbScalarGrid*>& grids, SamplerBank& bank,
                  int threads);

/// Calls underCap(factor) with factor 1, 2, 4, ... (up to 2^40) until it returns true: how a
/// scheme loosens its tolerance to stay under the tet cap, recorded in rep (capped, and the
/// factor in capLoosening, which the caller reports). False if it is still over.
template <class BuildFn>
bool loosenUnderCap(VdbToTetReport& rep, BuildFn&& underCap) {
    double factor = 1.0;
    for (int attempt = 0;; ++attempt, factor *= 2.0) {
        if (underCap(factor)) {
            rep.capLoosening = std::max(rep.capLoosening, factor);
            return true;
        }
        rep.capped = true;
        if (attempt == 40) return false;
    }
}

/// The voxel split: every dual voxel cell with a corner in the region, 5 tets each.
/// @throws ConversionError over o.maxTets.
TetMesh voxelSplit(const VdbScalarGrid& region, const Region& r, const VdbToTetOptions& o,
                   const std::vector<const VdbScalarGrid*>& grids, SamplerBank& bank,
                   Progress& progress);

/// The surface boundary (TetGen): lattice octree blocks inside, TetGen's tets between them and
/// the region's boundary surface, refined by the trilinear measure to `tolerance`.
/// @throws ConversionError if TetGen fails or the tool was built without it.
TetMesh surfaceRegionMesh(const VdbScalarGrid& region, const Region& r, const VdbToTetOptions& o,
                          double tolerance, const std::vector<const VdbScalarGrid*>& grids,
                          SamplerBank& bank, Progress& progress, VdbToTetReport& rep);

}  // namespace tetcast::vdb_detail
