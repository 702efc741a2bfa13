// A program outside the tcal tree, built against the installed package.
#include <cmath>
#include <cstdio>
#include <tcal/celestial.hpp>
#include <tcal/pointing.hpp>
#include <tcal/version.hpp>

int main() {
  tcal::Calibration cal;
  cal.T_i_t = tcal::euler_to_matrix({0.01, -0.02, 0.03});
  const tcal::Attitude att{123.0, 1.5, -2.0};
  const tcal::AzElDeg target{239.712, -0.118};
  const tcal::AzElDeg back = tcal::display(cal, att, tcal::guide(cal, att, target));
  const double err = std::hypot(back.az_deg - target.az_deg, back.el_deg - target.el_deg);
  std::printf("tcal %s consumer: round-trip error %.3g deg\n", tcal::kVersion, err);
  // The celestial part links ERFA, a private dependency of the static library.
  tcal::ObservingConditions c;
  c.utc = tcal::parse_utc("2024-03-20T12:07:30Z");
  c.site = {45.0, 0.0, 0.0};
  const double sun_el = tcal::observe_body(tcal::Body::sun, c).el_deg;
  std::printf("the Sun at noon of the equinox at 45 N: elevation %.3f deg\n", sun_el);
  return err < 1e-9 && std::abs(sun_el - 45.0) < 0.3 ? 0 : 1;
}
