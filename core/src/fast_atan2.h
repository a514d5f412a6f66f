#ifndef D2DELTA_CORE_SRC_FAST_ATAN2_H_
#define D2DELTA_CORE_SRC_FAST_ATAN2_H_

// Internal: a branch-free atan2 that compilers can vectorise with baseline
// SSE2 (no -march=native, no -ffast-math; the file using it is built with
// -fno-trapping-math so comparisons may be speculated), for batch kernels.
// Range reduction to [0, 1], then Cephes' rational approximation of atan (the
// one glibc-era libraries used), accurate to about 2 ulp in double.

#include <cmath>

namespace d2delta::core::internal {

inline double FastAtan2(double y, double x) {
  constexpr double kPi = 3.141592653589793238;
  constexpr double kPi2 = 1.570796326794896619;
  constexpr double kPi4 = 0.785398163397448310;
  constexpr double kMoreBits = 6.123233995736765886130e-17;
  const double ax = std::fabs(x);
  const double ay = std::fabs(y);
  // Every choice below is an arithmetic blend s * u + (1 - s) * v with s in
  // {0, 1}, and every division is unconditional (never by zero): a plain ?:
  // lets the compiler sink work into a branch, which stops vectorisation.
  const double sw = ay > ax ? 1.0 : 0.0;
  const double hi = sw * ay + (1.0 - sw) * ax;
  const double lo = sw * ax + (1.0 - sw) * ay;
  const double nz = hi > 0.0 ? 0.0 : 1.0;
  double a = lo / (hi + nz);
  const double s = a > 0.66 ? 1.0 : 0.0;
  const double shifted = (a - 1.0) / (a + 1.0);
  a = s * shifted + (1.0 - s) * a;
  const double z = a * a;
  // Cephes atan: a + a z P(z) / Q(z) on [-0.34, 0.66] after the pi/4 shift.
  const double p =
      (((-8.750608600031904122785e-1 * z - 1.615753718733365076637e1) * z -
        7.500855792314704667340e1) *
           z -
       1.228866684490136173410e2) *
          z -
      6.485021904942025371773e1;
  const double q =
      ((((z + 2.485846490142306297962e1) * z + 1.650270098316988542046e2) * z +
        4.328810604912902668951e2) *
           z +
       4.853903996359136964868e2) *
          z +
      1.945506571482613964425e2;
  double r = s * kPi4 + (a * (z * p / q) + a + s * (0.5 * kMoreBits));
  r = sw * (kPi2 - r + kMoreBits) + (1.0 - sw) * r;
  const double neg_x = x < 0.0 ? 1.0 : 0.0;
  r = neg_x * (kPi - r) + (1.0 - neg_x) * r;
  return std::copysign(r, y);
}

}  // namespace d2delta::core::internal

#endif  // D2DELTA_CORE_SRC_FAST_ATAN2_H_
