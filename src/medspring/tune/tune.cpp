#include "medspring/tune/tune.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "medspring/core/error.hpp"
#include "medspring/interact/interaction.hpp"
#include "medspring/interact/simulation.hpp"

namespace medspring {

namespace {

void check(const SpringModel& m, const TuneTarget& t) {
  if (t.point < 0 || t.point >= m.surface_points)
    throw InputError("tune point", std::to_string(t.point) + " is not one of the " +
                                       std::to_string(m.surface_points) + " surface points");
  if (!(t.min_mm > 0) || !(t.max_mm >= t.min_mm))
    throw InputError("tune thresholds", "expected 0 < min <= max (mm)");
  if (!(t.force_n.norm() > 0))
    throw InputError("tune force", "expected a non-zero force in newtons");
}

// Displacement (mm) of the loaded point along the force, and of the atom nearest it.
std::pair<double, double> respond(const SpringModel& base, const TuneTarget& t, double s, double si,
                                  TuneScaling scaling) {
  const SpringModel m = scaled_model(base, s, si, scaling);
  const Vec3 c = m.rest_positions.segment<3>(3 * t.point);
  const std::vector<int> pts = surface_points_near(m, c, 1e-3 * t.radius_mm);
  const Eigen::VectorXd x = settle_under_force(m, pts, {}, t.force_n);
  const Vec3 dir = t.force_n.normalized();
  const double d = 1e3 * (x.segment<3>(3 * t.point) - c).dot(dir);
  double di = 0, best = 1e300;
  for (int a = m.surface_points; a < m.num_points(); ++a) {
    const double r = (m.rest_positions.segment<3>(3 * a) - c).norm();
    if (r < best) {
      best = r;
      di = 1e3 * (x.segment<3>(3 * a) - m.rest_positions.segment<3>(3 * a)).dot(dir);
    }
  }
  return {d, di};
}

void pick_best(TuneResult& r, const TuneTarget& t) {
  if (r.steps.empty()) return;
  for (size_t k = 0; k < r.steps.size(); ++k)
    if (r.steps[k].within) {
      r.best = r.steps[k];
      r.converged = true;
      r.iterations_to_target = static_cast<int>(k) + 1;
      return;
    }
  // None landed: the closest to the band's middle, by ratio.
  const double mid = 0.5 * (t.min_mm + t.max_mm);
  auto miss = [&](const TuneStep& s) {
    return std::abs(std::log(std::max(s.displacement_mm, 1e-9) / mid));
  };
  r.best =
      *std::min_element(r.steps.begin(), r.steps.end(),
                        [&](const TuneStep& x, const TuneStep& y) { return miss(x) < miss(y); });
}

}  // namespace

const char* tune_scaling_name(TuneScaling scaling) {
  return scaling == TuneScaling::Paper ? "paper" : "stiffness";
}

TuneScaling parse_tune_scaling(const std::string& name, const std::string& where) {
  if (name == "stiffness" || name == "k-c") return TuneScaling::Stiffness;
  if (name == "paper" || name == "c-m-k") return TuneScaling::Paper;
  throw InputError(
      where, "is \"" + name + "\"; expected \"stiffness\" (k and c) or \"paper\" (c, m and k)");
}

SpringModel scaled_model(const SpringModel& model, double surface, double interior,
                         TuneScaling scaling) {
  SpringModel m = model;
  for (int f = 0; f < kSpringFamilies; ++f) {
    const SpringFamily fam = static_cast<SpringFamily>(f);
    scale_family(m, fam, is_interior(fam) ? interior : surface);
  }
  if (scaling == TuneScaling::Paper)
    for (int i = 0; i < m.num_points(); ++i) {
      const double f = i < m.surface_points ? surface : interior;
      m.mass[i] *= f;
      m.point_damping[i] *= f;
    }
  return m;
}

TuneResult tune_paper(const SpringModel& model, const TuneTarget& t,
                      const std::vector<std::array<double, 2>>& starts, int iterations,
                      TuneScaling scaling) {
  check(model, t);
  TuneResult r;
  const bool own_interior = t.interior_min_mm > 0 && t.interior_max_mm >= t.interior_min_mm;
  for (size_t st = 0; st < starts.size(); ++st) {
    double s = starts[st][0], si = starts[st][1];
    int last_move = 0, reversals = 0;
    for (int it = 0; it < iterations; ++it) {
      const auto [d, di] = respond(model, t, s, si, scaling);
      TuneStep step{"paper", static_cast<int>(st),          it, s, si, d,
                    di,      d >= t.min_mm && d <= t.max_mm};
      r.steps.push_back(step);
      if (step.within && (!own_interior || (di >= t.interior_min_mm && di <= t.interior_max_mm)))
        break;
      // Too soft (moved too far): stiffen x1.5; too stiff: soften x0.5. The same for the interior.
      const int move = d > t.max_mm ? 1 : d < t.min_mm ? -1 : 0;
      if (move != 0 && last_move != 0 && move != last_move) ++reversals;
      if (move != 0) last_move = move;
      s *= move > 0 ? 1.5 : move < 0 ? 0.5 : 1.0;
      const double ilo = own_interior ? t.interior_min_mm : t.min_mm,
                   ihi = own_interior ? t.interior_max_mm : t.max_mm;
      const double dj = own_interior ? di : d;
      si *= dj > ihi ? 1.5 : dj < ilo ? 0.5 : 1.0;
    }
    r.oscillates = r.oscillates || reversals >= 2;
  }
  pick_best(r, t);
  return r;
}

std::vector<ScaleTrial> calibrate_scale(const std::function<double(double)>& respond, double min,
                                        double max, int iterations, double start) {
  if (!(start > 0) || !std::isfinite(start))
    throw InputError("calibrator", "expected a positive starting scale");
  std::vector<ScaleTrial> trials;
  const double target = 0.5 * (min + max);
  // The response falls as the scale rises: work on u = log(scale), g(u) = log(d) - log(target).
  double u = std::log(start);
  double lo = -1e300, hi = 1e300;  // bracket: g(lo) > 0 (too soft), g(hi) < 0 (too stiff)
  double u_prev = 0, g_prev = 0;
  bool have_prev = false;
  for (int it = 0; it < iterations; ++it) {
    const double s = std::exp(u);
    const double d = respond(s);
    trials.push_back({s, d});
    if (d >= min && d <= max) break;
    const double g = std::log(std::max(d, 1e-300)) - std::log(target);
    if (g > 0)
      lo = std::max(lo, u);
    else
      hi = std::min(hi, u);
    double next;
    if (have_prev && std::abs(g - g_prev) > 1e-12) {
      next = u - g * (u - u_prev) / (g - g_prev);  // secant
    } else {
      next = u + g;  // linear response: d ~ 1/scale
    }
    // At most a factor of 100 per step (a response that hardly moves would send a secant step
    // far off), and inside the bracket once there is one (bisect otherwise).
    next = std::clamp(next, u - std::log(100.0), u + std::log(100.0));
    if (lo > -1e299 && hi < 1e299 && (next <= lo || next >= hi)) next = 0.5 * (lo + hi);
    u_prev = u;
    g_prev = g;
    have_prev = true;
    u = next;
  }
  return trials;
}

TuneResult calibrate(const SpringModel& model, const TuneTarget& t, int iterations,
                     TuneScaling scaling) {
  check(model, t);
  TuneResult r;
  calibrate_scale(
      [&](double s) {
        const auto [d, di] = respond(model, t, s, s, scaling);
        r.steps.push_back({"calibrator", 0, static_cast<int>(r.steps.size()), s, s, d, di,
                           d >= t.min_mm && d <= t.max_mm});
        return d;
      },
      t.min_mm, t.max_mm, iterations);
  pick_best(r, t);
  return r;
}

std::string tune_csv(const std::vector<TuneStep>& steps) {
  std::ostringstream out;
  out.precision(9);
  out << "method,start,iteration,surface_scale,interior_scale,displacement_mm,interior_"
         "displacement_mm,within\n";
  for (const TuneStep& s : steps)
    out << s.method << ',' << s.start << ',' << s.iteration << ',' << s.surface_scale << ','
        << s.interior_scale << ',' << s.displacement_mm << ',' << s.interior_displacement_mm << ','
        << (s.within ? 1 : 0) << '\n';
  return out.str();
}

}  // namespace medspring
