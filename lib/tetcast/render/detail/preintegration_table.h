#pragma once
/// @file preintegration_table.h
/// @brief Partial pre-integration (Moreland & Angel 2004): a table of the mean transmittance
/// Psi(a,b), independent of the transfer function.
///
/// @details The table has N x N float nodes (N = size(), 512 by default) over
/// gamma = 1 - 1/sqrt(1 + x), which maps the optical depth x in [0, inf) onto [0, 1]. Node
/// (i, j) holds Psi(a_i, b_j) with gamma(a_i) = i / (N-1) (row = front depth, column = back
/// depth); the last row and column (gamma = 1, infinite depth) hold 0. Lookup is bilinear in
/// (gamma_a, gamma_b); each node is computed with the accurate meanTransmittance. Memory:
/// 4 N^2 bytes (1 MiB at 512). Tables are shared between integrators of the same size.
///
/// Why not Moreland's gamma = x / (1 + x): for large b, Psi ~ sqrt(pi / 2b) ~ sqrt(1 - gamma)
/// there, a square-root singularity that bilinear lookup follows badly (measured max abs error
/// 1.4e-2 at N = 512). With the square-root map Psi is Lipschitz in gamma at both ends
/// (~(1 - gamma) for large b, ~(1 - gamma)^2 for large a).
#include <cmath>
#include <cstddef>
#include <memory>
#include <vector>

namespace tetcast {

class PreintegrationTable {
  public:
    /// Smallest and largest accepted sizes.
    static constexpr int MIN_SIZE = 2;
    static constexpr int MAX_SIZE = 4096;

    /// Builds the N x N table (N = size), in O(N^2).
    /// @throws ValueError if size is outside [MIN_SIZE, MAX_SIZE].
    explicit PreintegrationTable(int size);

    /// The table of that size, built once per process and shared.
    /// @throws ValueError as the constructor.
    static std::shared_ptr<const PreintegrationTable> shared(int size);

    /// Bilinear Psi at optical depths a, b >= 0 (NaN counts as 0, +inf as infinite depth).
    double psi(double a, double b) const {
        const double ga = gammaOf(a) * mScale;
        const double gb = gammaOf(b) * mScale;
        int i = int(ga);
        int j = int(gb);
        i = i < mSize - 2 ? i : mSize - 2;
        j = j < mSize - 2 ? j : mSize - 2;
        const double fa = ga - i;
        const double fb = gb - j;
        const float* row = mPsi.data() + std::size_t(i) * mSize + j;
        const double p00 = row[0], p01 = row[1];
        const double p10 = row[mSize], p11 = row[mSize + 1];
        const double top = p00 + fb * (p01 - p00);
        const double bottom = p10 + fb * (p11 - p10);
        return top + fa * (bottom - top);
    }

    int size() const { return mSize; }
    std::size_t memoryBytes() const { return mPsi.size() * sizeof(float); }

    /// 1 - 1/sqrt(1 + x) in [0, 1]; NaN and negatives give 0, huge and +inf give 1.
    static double gammaOf(double x) {
        if (!(x > 0)) return 0;
        if (x > 1e300) return 1;
        // x / (s (1 + s)) = 1 - 1/s with s = sqrt(1 + x), without cancellation for small x.
        const double s = std::sqrt(1 + x);
        return x / (s * (1 + s));
    }
    /// The depth of gamma in [0, 1) (inverse of gammaOf).
    static double depthOf(double gamma) {
        const double r = 1 - gamma;
        return gamma * (2 - gamma) / (r * r);
    }

  private:
    int mSize = 0;
    double mScale = 0;  ///< N - 1
    std::vector<float> mPsi;
};

}  // namespace tetcast
