#include "kinetics/eq11_ode.hpp"

#include <sundials/sundials_nvector.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <stdexcept>

#include "kinetics/cvode_handle.hpp"
#include "kinetics/rest_state.hpp"
#include "kinetics/shear_closed_forms.hpp"

namespace thixodem::kinetics {

namespace {

struct Eq11Data {
  const Rates* rates = nullptr;
  double t0_s = 0.0;
  double shear_rate_per_s = 0.0;
  long rhs_evals = 0;
};

int eq11_rhs_cvode(sunrealtype tstar, N_Vector /*y*/, N_Vector ydot, void* user_data) {
  auto* d = static_cast<Eq11Data*>(user_data);
  ++d->rhs_evals;
  N_VGetArrayPointer(ydot)[0] = eq11_rhs(*d->rates, d->t0_s, tstar, d->shear_rate_per_s);
  return 0;
}

// The right-hand side does not depend on x_fa: the Jacobian is exactly 0.
int eq11_jac_cvode(sunrealtype, N_Vector, N_Vector, SUNMatrix J, void*, N_Vector, N_Vector, N_Vector) {
  SM_ELEMENT_D(J, 0, 0) = 0.0;
  return 0;
}

}  // namespace

Eq11OdeResult eq11_cvode(const Rates& r, double t0_s, double shear_rate_per_s,
                         std::span<const double> tstar_s, double rtol, double atol) {
  if (!(t0_s >= 0.0)) throw std::invalid_argument("t0_s: must be >= 0 s");
  for (std::size_t i = 0; i < tstar_s.size(); ++i)
    if (!(tstar_s[i] >= 0.0) || (i > 0 && tstar_s[i] < tstar_s[i - 1]))
      throw std::invalid_argument("tstar_s: must be ascending and >= 0 s");
  Eq11OdeResult result;
  const double x0 = x_f_eq4(r, t0_s);
  if (tstar_s.empty()) return result;
  const double t_last = tstar_s.back();
  if (t_last == 0.0) {
    result.x_fa_raw.assign(tstar_s.size(), x0);
    return result;
  }
  Eq11Data data{&r, t0_s, shear_rate_per_s, 0};
  detail::CvodeHandle cvode(1, eq11_rhs_cvode, eq11_jac_cvode, &data);
  cvode.configure(rtol, atol, 1000000, 5);
  cvode.y()[0] = x0;
  cvode.restart(0.0, t_last);
  for (const double ts : tstar_s) {
    if (ts == 0.0) {
      result.x_fa_raw.push_back(x0);
      continue;
    }
    cvode.advance(ts);
    result.x_fa_raw.push_back(cvode.y()[0]);
  }
  const detail::CvodeCounters c = cvode.counters();
  result.steps = c.steps;
  result.rhs_evals = data.rhs_evals;
  return result;
}

}  // namespace thixodem::kinetics
