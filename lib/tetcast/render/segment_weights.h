#pragma once
/// @file segment_weights.h
/// @brief Closed forms of the associated-colour integral over one linear piece.
///
/// On a piece where colour c and extinction sigma are linear in u in [0,1] (front to back),
/// with optical depths a = sigma_f L and b = sigma_b L, the piece emits
/// `I = c_f * front + c_b * back` and transmits `transmittance = exp(-(a+b)/2)`, where
/// `front = 1 - Psi`, `back = Psi - zeta` and `Psi(a,b) = int_0^1 T(u) du` is the mean
/// transmittance, `T(u) = exp(-(a u + (b-a) u^2 / 2))` (numerics.md, section 1b).
///
/// @details Evaluation, chosen for relative accuracy ~1e-15 everywhere:
/// - max(a,b) <= 1: Gauss-Legendre applied to front = int (1-u) sigma L T du and
///   back = int u sigma L T du directly. Both integrands are positive, so nothing cancels as
///   the depth goes to 0. The exponent is quadratic in u, so an N-point rule errs by about
///   D^(N-1) relative at depth D = max(a,b): 5 nodes up to 0.01, 6 up to 0.1 and 8 up to 1
///   keep it below 2.2e-15 (1e-14 at depth 1; bench/accuracy/gauss_legendre_error.py prints
///   the table), with the exponentials as branch-free Taylor polynomials of the degree each
///   range needs.
/// - otherwise the closed form with erfcx (b > a) or Dawson's function (b < a), written so
///   that the exponential factor is exactly zeta (never exp of a difference of large
///   squares), and -expm1(-a)/a for b == a.
/// Depths above 1e200 (and +inf) are clamped to 1e200: the result is then 0 transmittance
/// and the front colour to within 1e-100. NaN or negative depths count as 0.
namespace tetcast {

/// The weights of one linear piece: I = c_f * front + c_b * back, T *= transmittance.
struct SegmentWeights {
    double front = 0;          ///< 1 - Psi, >= 0
    double back = 0;           ///< Psi - zeta, >= 0
    double transmittance = 1;  ///< zeta = exp(-(a+b)/2)
};

/// Weights of a linear piece with front and back optical depths a and b (see file doc).
SegmentWeights segmentWeights(double a, double b);

/// Psi(a,b) by the closed form alone (erfcx / Dawson / expm1), for any a, b >= 0. Loses
/// relative accuracy in 1 - Psi as the depth goes to 0; segmentWeights avoids that.
double meanTransmittanceClosedForm(double a, double b);

/// Psi(a,b), the mean transmittance over the piece, accurate everywhere.
double meanTransmittance(double a, double b);

}  // namespace tetcast
