#pragma once
/// @file tune.hpp
/// @brief Fitting a model's stiffness to a force-displacement target (the paper's section 2.4,
/// last paragraph), two ways:
///   - the paper's scheme, exactly: apply the force to a surface point, let the model settle;
///     displacement above the maximum threshold: the surface's parameters x1.5, below the
///     minimum: x0.5; the same for the interior, judged by the atom nearest the point; from
///     several starts, keep the best. Between close thresholds x1.5 then x0.5 never settles.
///   - a calibrator that converges: secant steps on log(scale) against log(displacement)
///     (bracketed, so it cannot run away) to the target displacement, surface and interior
///     scaled together (their ratio kept).
/// Either way a scale multiplies the springs' k and c (TuneScaling::Stiffness, the default:
/// the organ keeps its mass) or, as the paper does, c, m and k together (TuneScaling::Paper).

#include <functional>
#include <string>
#include <vector>

#include "medspring/model/spring_model.hpp"

namespace medspring {

/// @brief The response to fit: `force_n` on the surface points within `radius_mm` of surface
/// point `point` should settle with that point displaced between `min_mm` and `max_mm`
/// (target for the calibrator: their middle).
struct TuneTarget {
  int point = 0;
  Vec3 force_n = Vec3(0, 0, -1);
  double radius_mm = 5;
  double min_mm = 4, max_mm = 6;
  double interior_min_mm = -1,
         interior_max_mm = -1;  ///< the paper's interior test (< 0: follow the surface's)
};

/// @brief What a tuning scale multiplies.
enum class TuneScaling {
  /// The springs' stiffness and damping: the organ keeps its mass (a measured quantity) and
  /// its point dampers, so a stiffer fit also oscillates faster.
  Stiffness,
  /// The paper's: the springs' k and c and the points' masses and point dampers together,
  /// which keeps the model's periods and damping ratios and scales its weight.
  Paper,
};

/// @brief "stiffness" or "paper".
const char* tune_scaling_name(TuneScaling scaling);
/// @brief The scaling of a name tune_scaling_name() gives ("k-c" and "c-m-k" also read).
/// @throws InputError naming `where` otherwise
TuneScaling parse_tune_scaling(const std::string& name, const std::string& where);

/// @brief One evaluated setting.
struct TuneStep {
  std::string method;  ///< "paper" or "calibrator"
  int start = 0, iteration = 0;
  double surface_scale = 1, interior_scale = 1;  ///< factors on the model's k and c
  double displacement_mm = 0, interior_displacement_mm = 0;
  bool within = false;
};

struct TuneResult {
  std::vector<TuneStep> steps;
  TuneStep best;                  ///< the within-range step reached first, else the closest
  bool converged = false;         ///< a step landed within [min, max]
  int iterations_to_target = -1;  ///< evaluations until then (-1: never)
  bool oscillates = false;        ///< the paper's scheme went back and forth across the range
};

/// @brief The paper's scheme from each start (a pair of surface and interior factors), at
/// most `iterations` evaluations per start.
/// @throws InputError for a target point that is not a surface point or bad thresholds
TuneResult tune_paper(const SpringModel& model, const TuneTarget& target,
                      const std::vector<std::array<double, 2>>& starts, int iterations = 12,
                      TuneScaling scaling = TuneScaling::Stiffness);

/// @brief One setting the calibrator tried: a scale and the response it gave.
struct ScaleTrial {
  double scale = 1, response = 0;
};

/// @brief The calibrator's search by itself: from scale `start`, finds a scale s at which
/// `respond(s)`, a response that falls as s rises (a displacement against a stiffness factor),
/// lands in [min, max], by secant steps on log s against log response, kept inside the bracket
/// found so far. At most `iterations` evaluations; returns every trial, the last one landed
/// when any did.
std::vector<ScaleTrial> calibrate_scale(const std::function<double(double)>& respond, double min,
                                        double max, int iterations = 12, double start = 1);

/// @brief The converging calibrator, at most `iterations` evaluations.
TuneResult calibrate(const SpringModel& model, const TuneTarget& target, int iterations = 12,
                     TuneScaling scaling = TuneScaling::Stiffness);

/// @brief `model` with surface families' k and c times `surface` and interior families' times
/// `interior`; with TuneScaling::Paper also the surface points' masses and point dampers times
/// `surface` and the atoms' times `interior`.
SpringModel scaled_model(const SpringModel& model, double surface, double interior,
                         TuneScaling scaling = TuneScaling::Stiffness);

/// @brief The steps as CSV: method, start, iteration, surface_scale, interior_scale,
/// displacement_mm, interior_displacement_mm, within.
std::string tune_csv(const std::vector<TuneStep>& steps);

}  // namespace medspring
