#include "tcal/angle.hpp"

namespace tcal {
namespace {
double wrap_positive(double x, double period) {
  double r = std::fmod(x, period);
  if (r < 0.0) r += period;
  if (r >= period) r = 0.0;  // -tiny + period rounds to period
  return r + 0.0;            // turns -0 into +0
}
double wrap_symmetric(double x, double period) {
  double r = wrap_positive(x, period);  // [0, period)
  if (r > period / 2.0) r -= period;    // (-period/2, period/2]
  return r + 0.0;
}
}  // namespace

double wrap_0_360_deg(double deg) { return wrap_positive(deg, 360.0); }
double wrap_pm180_deg(double deg) { return wrap_symmetric(deg, 360.0); }
double wrap_0_2pi_rad(double rad) { return wrap_positive(rad, 2.0 * kPi); }
double wrap_pm_pi_rad(double rad) { return wrap_symmetric(rad, 2.0 * kPi); }

}  // namespace tcal
