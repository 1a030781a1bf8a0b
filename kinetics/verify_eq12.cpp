#include "kinetics/verify_eq12.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "kinetics/eq11_ode.hpp"
#include "kinetics/gsl_crosscheck.hpp"
#include "kinetics/paper_series.hpp"
#include "kinetics/rest_state.hpp"
#include "kinetics/shear_closed_forms.hpp"

namespace thixodem::kinetics {

const char* unit_reading_name(UnitReading u) {
  return u == UnitReading::si ? "si" : "paper-table";
}

namespace {

Rates series_rates(int series, UnitReading units) {
  KineticParameters p = paper_series(series);
  p.units = units;
  return derive_rates(p);
}

// printed − exact, term by term (audit A2), in fractions of N, in the reading's units.
void errata_terms(const Rates& r, double t0_s, double tstar_s, double shear, Eq12GridPoint& g) {
  const double T = r.time_unit_s;
  const double t0 = t0_s / T, ts = tstar_s / T;
  const double beta = r.beta_per_s * T;
  const double C = r.c_per_s(shear) * T;
  const double N = r.N, Nd0 = r.N_d0;
  const double kT8 = 8.0 * r.kT_J, eta3 = 3.0 * r.eta_Pa_s;
  const double lnU = std::log(kT8 * Nd0 * (t0 + ts) + eta3);
  const double lnL = std::log(kT8 * Nd0 * t0 + eta3);
  g.err_beta_terms = -C * beta * ts * (2.0 * t0 + ts) * (N - 1.0) / 2.0 / N;
  g.err_log_upper = -C * eta3 * (N - 1.0) / (kT8 * N) * lnU / N;
  g.err_log_lower = +C * eta3 * (N - Nd0) / (kT8 * N) * lnL / N;
  g.errata_sum_residual =
      (g.printed - g.exact) - (g.err_beta_terms + g.err_log_upper + g.err_log_lower);
}

void track(Eq12Extreme& e, double v, int index) {
  if (e.index < 0 || v > e.value) {
    e.value = v;
    e.index = index;
  }
}

std::string describe(const Eq12GridPoint& g) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "series %d, %s, t0 = %g min, t* = %g s, shear rate = %g 1/s",
                g.series, unit_reading_name(g.units), g.t0_min, g.tstar_s, g.shear_rate_per_s);
  return buf;
}

std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

Eq12NamedCheck named(std::string name, double expected, double found, double tol) {
  return Eq12NamedCheck{std::move(name), expected, found, tol, std::fabs(found - expected) <= tol};
}

}  // namespace

Eq12VerifyReport verify_eq12(const Eq12VerifyOptions& opt) {
  Eq12VerifyReport rep;
  rep.options = opt;
  std::vector<double> tstars = opt.tstar_s;
  std::sort(tstars.begin(), tstars.end());

  for (const UnitReading units : opt.readings) {
    Eq12ReadingSummary sum;
    sum.units = units;
    for (const int series : opt.series) {
      const Rates r = series_rates(series, units);
      for (const double t0_min : opt.t0_min) {
        const double t0_s = t0_min * 60.0;
        for (const double shear : opt.shear_rate_per_s) {
          const Eq11OdeResult ode = eq11_cvode(r, t0_s, shear, tstars, opt.cvode_rtol, opt.cvode_atol);
          for (std::size_t k = 0; k < tstars.size(); ++k) {
            Eq12GridPoint g;
            g.series = series;
            g.units = units;
            g.t0_min = t0_min;
            g.tstar_s = tstars[k];
            g.shear_rate_per_s = shear;
            g.c_per_s = r.c_per_s(shear);
            g.x_f_t0 = x_f_eq4(r, t0_s);
            const ShearClosedForm ex = eq12_exact(r, t0_s, g.tstar_s, shear);
            const ShearClosedForm pr = eq12_printed(r, t0_s, g.tstar_s, shear);
            g.exact = ex.x_fa_raw;
            g.printed = pr.x_fa_raw;
            g.exact_would_clamp = ex.clamped;
            g.printed_would_clamp = pr.clamped;
            const QuadratureResult q = eq11_quadrature(r, t0_s, g.tstar_s, shear);
            g.quadrature = q.x_fa_raw;
            g.quadrature_error_estimate = q.abs_error_estimate;
            g.cvode = ode.x_fa_raw[k];
            g.eq10 = eq10_exponential(r, t0_s, g.tstar_s, shear).x_fa_raw;
            errata_terms(r, t0_s, g.tstar_s, shear, g);

            const int idx = static_cast<int>(rep.points.size());
            rep.points.push_back(g);
            ++sum.points;
            sum.exact_clamps += g.exact_would_clamp ? 1 : 0;
            sum.printed_clamps += g.printed_would_clamp ? 1 : 0;
            track(sum.quadrature_vs_exact, std::fabs(g.quadrature - g.exact), idx);
            track(sum.cvode_vs_exact, std::fabs(g.cvode - g.exact), idx);
            track(sum.quadrature_vs_cvode, std::fabs(g.quadrature - g.cvode), idx);
            track(sum.printed_vs_exact, std::fabs(g.printed - g.exact), idx);
            track(sum.printed_above_one, g.printed, idx);
            track(sum.errata_sum_residual, std::fabs(g.errata_sum_residual), idx);
            if (g.tstar_s == 0.0) {
              track(sum.initial_condition_exact, std::fabs(g.exact - g.x_f_t0), idx);
              track(sum.initial_condition_printed, std::fabs(g.printed - g.x_f_t0), idx);
            }
          }
        }
      }
    }
    rep.summaries.push_back(sum);
  }

  // The audit's numbers re-derived (A2, P4, P5), independent of the grid options.
  {
    const Rates s1 = series_rates(1, UnitReading::si);
    auto defect = [&](double t0_s, double shear) {
      return eq12_printed(s1, t0_s, 0.0, shear).x_fa_raw - x_f_eq4(s1, t0_s);
    };
    rep.audit_checks.push_back(named("P4 printed Eq 12 initial-condition defect, S1 si t0=0, 1 1/s",
                                     6.7279e-5, defect(0.0, 1.0), 1e-9));
    rep.audit_checks.push_back(named("P4 printed Eq 12 initial-condition defect, S1 si t0=10 min, 10 1/s",
                                     -2.6335e-4, defect(600.0, 10.0), 1e-8));
    const double pr = eq12_printed(s1, 1800.0, 300.0, 10.0).x_fa_raw;
    const double ex = eq12_exact(s1, 1800.0, 300.0, 10.0).x_fa_raw;
    rep.audit_checks.push_back(named("P5 printed Eq 12, S1 si t0=30 min, 10 1/s, t*=300 s", 0.7286732, pr, 2e-7));
    rep.audit_checks.push_back(named("P5 exact Eq 12, S1 si t0=30 min, 10 1/s, t*=300 s", 0.7460087, ex, 2e-7));
    rep.audit_checks.push_back(named("P5 printed - exact, S1 si t0=30 min, 10 1/s, t*=300 s", -0.0173355, pr - ex, 2e-7));
    const Rates s1t = series_rates(1, UnitReading::paper_table);
    rep.audit_checks.push_back(named("A2 printed Eq 12 > N in paper-table units, S1 t0=10 min, 10 1/s, t*=300 s",
                                     1.0056, eq12_printed(s1t, 600.0, 300.0, 10.0).x_fa_raw, 1e-4));
    rep.audit_checks.push_back(named("B4 exact Eq 12 in paper-table units, S1 t0=10 min, 10 1/s, t*=300 s",
                                     0.6114, eq12_exact(s1t, 600.0, 300.0, 10.0).x_fa_raw, 1e-4));
  }

  rep.pass = true;
  auto fail = [&](const std::string& why) {
    rep.pass = false;
    rep.failures.push_back(why);
  };
  for (const Eq12ReadingSummary& s : rep.summaries) {
    const std::string u = unit_reading_name(s.units);
    if (s.points == 0) continue;
    if (!(s.quadrature_vs_exact.value <= opt.tol_quadrature))
      fail(u + ": |quadrature - exact| = " + sci(s.quadrature_vs_exact.value) + " > " +
           sci(opt.tol_quadrature) + " at " + describe(rep.points[static_cast<std::size_t>(s.quadrature_vs_exact.index)]));
    if (!(s.cvode_vs_exact.value <= opt.tol_cvode))
      fail(u + ": |CVODE - exact| = " + sci(s.cvode_vs_exact.value) + " > " +
           sci(opt.tol_cvode) + " at " + describe(rep.points[static_cast<std::size_t>(s.cvode_vs_exact.index)]));
    if (s.initial_condition_exact.index >= 0 && !(s.initial_condition_exact.value <= opt.tol_initial))
      fail(u + ": exact Eq 12 misses its initial condition by " + sci(s.initial_condition_exact.value));
    if (!(s.errata_sum_residual.value <= opt.tol_errata_residual))
      fail(u + ": the errata terms leave " + sci(s.errata_sum_residual.value) +
           " of printed - exact unexplained at " + describe(rep.points[static_cast<std::size_t>(s.errata_sum_residual.index)]));
  }
  for (const Eq12NamedCheck& c : rep.audit_checks)
    if (!c.pass) fail(c.name + ": found " + sci(c.found) + ", audit " + sci(c.expected));
  return rep;
}

}  // namespace thixodem::kinetics
