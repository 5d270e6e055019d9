#pragma once
// Oil with undissolved air, closed form, so that the chamber equations and the stored
// energy come from one density law (and energy is conserved exactly when no oil flows).
//   specific volume v(p) = v_oil(p) + v_air(p)      (m^3/kg, p absolute, Pa)
//   v_oil = exp(-(p - p_atm) / beta0) / rho0        (constant tangent bulk modulus beta0)
//   v_air = a p^(-1/n)                              (polytropic air, fraction x0 at p_atm)
// The compressibility 1/beta = -v'/v, and the specific stored energy e(p) = -int p dv.

#include <algorithm>
#include <cmath>

#include "zbar/simulation/parameters.hpp"

namespace zbar::simulation::detail {

class Oil {
 public:
  explicit Oil(const HydraulicParameters& h, bool with_air = true)
      : rho0_(h.oil_density_kg_per_m3), beta0_(h.oil_bulk_modulus_Pa), p_atm_(h.atmosphere_Pa),
        n_(h.air_polytropic_index) {
    const double x0 = with_air ? h.air_fraction_at_atmosphere : 0.0;
    a_ = x0 / (1.0 - x0) / rho0_ * std::pow(p_atm_, 1.0 / n_);
  }
  double specific_volume(double p) const { return v_oil(p) + v_air(p); }
  // -dv/dp, m^3/(kg Pa)
  double specific_compliance(double p) const { return v_oil(p) / beta0_ + a_ / n_ * std::pow(p, -1.0 / n_ - 1.0); }
  // 1 / effective bulk modulus = -v'/v
  double compressibility(double p) const { return specific_compliance(p) / specific_volume(p); }
  double specific_energy(double p) const {
    const double U = (p - p_atm_) / beta0_;
    const double eu = std::exp(-U);
    const double oil = (p_atm_ * (1.0 - eu) + beta0_ * (1.0 - (1.0 + U) * eu)) / rho0_;
    const double k = 1.0 - 1.0 / n_;
    const double air = a_ / n_ * (std::pow(p, k) - std::pow(p_atm_, k)) / k;
    return oil + air;
  }

 private:
  double v_oil(double p) const { return std::exp(-(p - p_atm_) / beta0_) / rho0_; }
  double v_air(double p) const { return a_ * std::pow(p, -1.0 / n_); }
  double rho0_, beta0_, p_atm_, n_, a_ = 0.0;
};

}  // namespace zbar::simulation::detail
