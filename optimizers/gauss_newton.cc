#include "optimizers/gauss_newton.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <ostream>
#include <sstream>
#include <string>

namespace pemcal {

namespace {
// Keys of the line-search version of this backend: refused with a note
// rather than silently ignored, so that an old experiment file says what
// changed.
const char* kRemovedKeys[] = {"line_search",
                              "armijo_c1",
                              "wolfe_c2",
                              "max_line_search_evaluations",
                              "decrement_tolerance",
                              "parameter_tolerance"};
}  // namespace

GaussNewtonOptions GaussNewtonOptions::FromConfig(const ConfigNode& s) {
  GaussNewtonOptions o;
  s.Accept("name");
  for (const char* key : kRemovedKeys) {
    if (s.Has(key)) {
      s.AddError(key,
                 "no longer used: gauss_newton is a trust-region method and converges when the "
                 "scaled gradient is below scaled_gradient_tolerance (README, \"Optimizer "
                 "backends\"); delete this key");
    }
  }
  // The ranges are Validate()'s rules, so that every value accepted here runs.
  o.max_iterations = s.GetInt("max_iterations", o.max_iterations, 0, 100000);
  o.scaled_gradient_tolerance = ParseScaledGradientTolerance(s);
  o.initial_trust_radius = s.GetDouble("initial_trust_radius", o.initial_trust_radius, 0.0, 1e300);
  o.max_trust_radius = s.GetDouble("max_trust_radius", o.max_trust_radius, 1e-300, 1e300);
  o.min_trust_radius = s.GetDouble("min_trust_radius", o.min_trust_radius, 0.0, 1e300);
  o.max_consecutive_rejections =
      s.GetInt("max_consecutive_rejections", o.max_consecutive_rejections, 1, 100000);
  o.function_tolerance = s.GetDouble("function_tolerance", o.function_tolerance, 0.0, 1.0);
  o.stall_iterations = s.GetInt("stall_iterations", o.stall_iterations, 1, 100000);
  if (o.min_trust_radius >= o.max_trust_radius) {
    s.AddError("min_trust_radius", "must be smaller than max_trust_radius");
  }
  if (o.initial_trust_radius > o.max_trust_radius) {
    s.AddError("initial_trust_radius", "must not exceed max_trust_radius");
  }
  return o;
}

std::string GaussNewtonOptions::Validate() const {
  if (max_iterations < 0) return "max_iterations must be >= 0";
  if (!(scaled_gradient_tolerance >= 1e-12 && scaled_gradient_tolerance <= 1e3)) {
    return "scaled_gradient_tolerance must lie in [1e-12, 1e3]";
  }
  if (!(initial_trust_radius >= 0.0)) return "initial_trust_radius must be >= 0";
  if (!(max_trust_radius > 0.0)) return "max_trust_radius must be > 0";
  if (!(min_trust_radius >= 0.0 && min_trust_radius < max_trust_radius)) {
    return "min_trust_radius must lie in [0, max_trust_radius)";
  }
  if (initial_trust_radius > max_trust_radius) {
    return "initial_trust_radius must not exceed max_trust_radius";
  }
  if (max_consecutive_rejections < 1) return "max_consecutive_rejections must be >= 1";
  if (!(function_tolerance >= 0.0 && function_tolerance <= 1.0)) {
    return "function_tolerance must lie in [0, 1]";
  }
  if (stall_iterations < 1) return "stall_iterations must be >= 1";
  return "";
}

namespace internal {

TrustRegionModel::TrustRegionModel(const Eigen::MatrixXd& A, const Eigen::VectorXd& c) {
  if (!A.allFinite() || !c.allFinite() || A.rows() != c.size()) return;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A);
  if (eig.info() != Eigen::Success) return;
  vectors_ = eig.eigenvectors();
  values_ = eig.eigenvalues();
  along_ = vectors_.transpose() * c;
  // Directions the data do not determine are not stepped along (a
  // truncated Gauss-Newton step): there the model's minimiser is arbitrarily
  // far, and the cost's true shape there is nothing a quadratic predicts.
  for (int i = 0; i < values_.size(); ++i) {
    if (values_[i] < kIdentifiabilityThreshold) {
      values_[i] = 1.0;
      along_[i] = 0.0;
    }
  }
  gn_length_ = LengthAt(0.0);
  ok_ = std::isfinite(gn_length_);
}

double TrustRegionModel::LengthAt(double lambda) const {
  return along_.cwiseQuotient((values_.array() + lambda).matrix()).norm();
}

Eigen::VectorXd TrustRegionModel::Step(double radius, double* predicted, bool* on_boundary) const {
  double lambda = 0.0;
  *on_boundary = gn_length_ > radius;
  if (*on_boundary) {
    // |p(lambda)| = radius: Newton's method on 1/|p| - 1/radius, which is
    // concave and increasing in lambda, so that the iterates from the left
    // rise monotonically to the root; bisection guards it. lambda = |c| /
    // radius is an upper bound (there |p| <= |c| / lambda = radius).
    double lo = 0.0, hi = along_.norm() / radius;
    for (int it = 0; it < 100; ++it) {
      const double length = LengthAt(lambda);
      if (std::abs(length - radius) <= 1e-12 * radius) break;
      if (length > radius) {
        lo = lambda;
      } else {
        hi = lambda;
      }
      const Eigen::ArrayXd denom = values_.array() + lambda;
      // d|p|/dlambda = -sum c^2 / (mu + lambda)^3 / |p|; phi' = -(d|p|/dlambda) / |p|^2.
      const double d_length = -(along_.array().square() / denom.cube()).sum() / length;
      const double d_phi = -d_length / (length * length);
      const double newton = lambda - (1.0 / length - 1.0 / radius) / d_phi;
      lambda = (newton > lo && newton < hi) ? newton : 0.5 * (lo + hi);
      if (hi - lo <= 1e-15 * hi) break;
    }
  }
  const Eigen::ArrayXd denom = values_.array() + lambda;
  const Eigen::VectorXd q = -(along_.array() / denom).matrix();
  // -m(p) = sum c^2 (mu + 2 lambda) / (2 (mu + lambda)^2), in eigen coordinates.
  *predicted =
      (along_.array().square() * (values_.array() + 2.0 * lambda) / (2.0 * denom.square())).sum();
  return vectors_ * q;
}

}  // namespace internal

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// The point the iteration stands on, with everything evaluated there.
// A step is taken only when it gave at least a tenth of the decrease the
// model predicted. The usual 1e-4 would accept any decrease, and with the
// Fisher information as the model that includes overshoots into regions
// where Fisher scoring crawls: a noise log-s.d. started far below the
// residuals, stepped far above its optimum, lowers the cost but then comes
// back by only 1/2 per iteration (there the Fisher information of a log-s.d.,
// 2 per sample, is far larger than the cost's curvature).
constexpr double kAcceptRatio = 0.1;

// A ratio above 1.25 on an interior step means the cost is flatter along the
// step than the model (see the extension in Minimize); 16 bounds how far one
// cost-only evaluation may reach.
constexpr double kExtendRatio = 1.25;
constexpr double kMaxExtension = 16.0;
// The mirror: two accepted interior steps in a row with a ratio below 0.7
// mean the cost is steeper along the steps than the model, which then
// overshoots by a fixed fraction and converges linearly (the gradient
// flips sign and shrinks by |1 - A/a| per step, A/a the curvature ratio;
// on the MPU-9150 log with the lever arm free, ratio 0.39: A/a = 1.6, 0.6
// per step, 28 iterations). The same plane quadratic then finds the
// shorter step.
constexpr double kShortenRatio = 0.7;

// The relative rounding error of a cost V summed over N samples grows like
// sqrt(N) epsilon; 1e-14 (45 epsilon) is that of a few thousand terms. A
// decrease smaller than this times |V| cannot be told from rounding.
constexpr double kCostRoundingFloor = 1e-14;

// The split step (gauss_newton.h): tried when both groups' parts of the
// step move by more than this many standard errors (far from the optimum;
// near it the Fisher model is good and the three cost-only passes would be
// spent for nothing).
constexpr double kSplitMinLength = 1.0;
// ... and while the scaled gradient is above this (a predicted decrease of
// 50 or more): below it, on the bundled logs with every block free, a split
// never saved an iteration but cost three passes (imucal's session: 53
// evaluations against 40, both in 15 iterations).
constexpr double kSplitMinScaledGradient = 10.0;
// The plane quadratic's minimiser is evaluated only when it is farther than
// this (in its coefficients) from the three corners already evaluated.
constexpr double kSplitNewPoint = 0.1;

struct Point {
  Eigen::VectorXd x, g;
  Eigen::MatrixXd fisher;
  double cost = 0.0;
  double nu = 0.0;  ///< scaled gradient
};

bool EvaluateAll(const Objective& objective, Point* p) {
  if (!objective.Evaluate(p->x, &p->cost, &p->g, &p->fisher)) return false;
  if (!std::isfinite(p->cost) || !p->g.allFinite() || !p->fisher.allFinite()) return false;
  p->nu = ScaledGradient(p->g, p->fisher);
  return std::isfinite(p->nu);
}

// Whether both groups' parts of the scaled step p are longer than
// kSplitMinLength (groups: Objective::StepGroups, one label per entry).
bool BothPartsMove(const Eigen::VectorXd& p, const std::vector<int>& groups) {
  double length[2] = {0.0, 0.0};
  for (int i = 0; i < p.size(); ++i) length[groups[i] != 0] += p[i] * p[i];
  return length[0] > kSplitMinLength * kSplitMinLength &&
         length[1] > kSplitMinLength * kSplitMinLength;
}

// The split step: with `step` = a + b (a: the model parameters' part, b:
// the noise parameters'), the cost along x + alpha a + beta b is fitted by
// the quadratic through V(x), its exact slopes g.a and g.b, and the costs at
// x + a, x + b and x + a + b (three cost-only passes); its minimiser,
// clamped to [0, 1]^2 (inside the trust region, since a and b have disjoint
// entries), is evaluated too unless it is one of those corners. *chosen is
// the lowest of the points evaluated other than x + a + b, *cost its cost;
// *full_cost is that of x + a + b. False when one of the three cannot be
// evaluated; true with *cost = +inf when x + a + b is the lowest.
bool SplitStep(const Objective& objective,
               const Point& here,
               const Eigen::VectorXd& step,
               const std::vector<int>& groups,
               Eigen::VectorXd* chosen,
               double* cost,
               double* full_cost,
               int* evaluations) {
  const int n = static_cast<int>(step.size());
  Eigen::VectorXd a = step, b = step;
  for (int i = 0; i < n; ++i) (groups[i] != 0 ? a : b)[i] = 0.0;
  auto cost_at = [&](const Eigen::VectorXd& d, double* c) {
    ++*evaluations;
    return objective.Evaluate(here.x + d, c, nullptr, nullptr) && std::isfinite(*c);
  };
  double ca, cb, cab;
  if (!cost_at(a, &ca) || !cost_at(b, &cb) || !cost_at(step, &cab)) return false;
  *full_cost = cab;
  const double sa = here.g.dot(a), sb = here.g.dot(b);
  const double haa = 2.0 * (ca - here.cost - sa), hbb = 2.0 * (cb - here.cost - sb);
  const double hab = cab - here.cost - sa - sb - 0.5 * (haa + hbb);
  Eigen::Matrix2d H;
  H << haa, hab, hab, hbb;
  *cost = std::numeric_limits<double>::infinity();
  double best = cab;
  if (ca < best) {
    best = ca;
    *chosen = a;
    *cost = ca;
  }
  if (cb < best) {
    best = cb;
    *chosen = b;
    *cost = cb;
  }
  if (haa > 0.0 && H.determinant() > 0.0) {
    const Eigen::Vector2d ab = (-H.inverse() * Eigen::Vector2d(sa, sb)).cwiseMax(0.0).cwiseMin(1.0);
    const double to_corner = std::min({ab.norm(),
                                       (ab - Eigen::Vector2d(1.0, 0.0)).norm(),
                                       (ab - Eigen::Vector2d(0.0, 1.0)).norm(),
                                       (ab - Eigen::Vector2d(1.0, 1.0)).norm()});
    double c;
    const Eigen::VectorXd d = ab[0] * a + ab[1] * b;
    if (to_corner > kSplitNewPoint && cost_at(d, &c) && c < best) {
      *chosen = d;
      *cost = c;
    }
  }
  return true;
}

}  // namespace

Summary GaussNewtonOptimizer::Minimize(const Objective& objective, Eigen::VectorXd* x) const {
  const auto start = Clock::now();
  Summary summary;
  summary.optimizer = name();
  summary.scaled_gradient_tolerance = options_.scaled_gradient_tolerance;
  objective.ResetCounts();
  auto finish = [&](TerminationType type, const std::string& message) {
    summary.termination = type;
    summary.message = message;
    summary.evaluations = objective.counts();
    summary.wall_time_s = Seconds(start, Clock::now());
    return summary;
  };
  const std::string invalid = options_.Validate();
  if (!invalid.empty()) return finish(TerminationType::kInvalidOptions, invalid);
  if (!objective.HasCurvature()) {
    return finish(TerminationType::kInvalidOptions, "the objective provides no curvature");
  }
  if (x->size() != objective.NumParameters()) {
    return finish(TerminationType::kInvalidOptions,
                  "x has " + std::to_string(x->size()) + " entries; the objective has " +
                      std::to_string(objective.NumParameters()) + " parameters");
  }
  Point here;
  here.x = *x;
  if (!EvaluateAll(objective, &here)) {
    return finish(TerminationType::kNumericalFailure,
                  "the cost, gradient or Fisher information cannot be evaluated at the initial "
                  "parameters");
  }
  summary.initial_cost = summary.final_cost = here.cost;
  summary.gradient_max_norm = here.g.lpNorm<Eigen::Infinity>();
  summary.scaled_gradient = here.nu;
  if (log_) {
    PrintIterationHeader(*log_);
    IterationRecord r0;
    r0.cost = here.cost;
    r0.gradient_norm = summary.gradient_max_norm;
    r0.scaled_gradient = here.nu;
    r0.step_norm = r0.step_size = std::numeric_limits<double>::quiet_NaN();
    r0.total_time_s = Seconds(start, Clock::now());
    PrintIterationRow(*log_, r0);
  }
  const int n = static_cast<int>(here.x.size());
  const double tol = options_.scaled_gradient_tolerance;
  // The split step needs both groups among the free parameters.
  const std::vector<int> groups = objective.StepGroups();
  const bool can_split =
      static_cast<int>(groups.size()) == n &&
      std::find(groups.begin(), groups.end(), 0) != groups.end() &&
      std::find_if(groups.begin(), groups.end(), [](int g) { return g != 0; }) != groups.end();

  // d_i = sqrt(I_ii) at the current point: the model is then the
  // unit-diagonal Fisher matrix, the same scaling as the convergence test
  // (ScaledGradient), so that the directions the step leaves out are exactly
  // those the test leaves out. A parameter without information keeps its units.
  auto unit_scale = [&]() {
    Eigen::VectorXd s = here.fisher.diagonal().cwiseMax(0.0).cwiseSqrt();
    for (int i = 0; i < n; ++i) s[i] = s[i] > 0.0 ? s[i] : 1.0;
    return s;
  };
  double radius = options_.initial_trust_radius;  // 0: set from the first step
  bool speculate = true;
  int rejections_in_a_row = 0, small_steps_in_a_row = 0;
  Eigen::VectorXd previous_step;  // the last accepted step (for the extension)
  double previous_rho = 1.0;      // its ratio
  TerminationType status = TerminationType::kMaxIterations;
  std::string message = "reached max_iterations";
  if (here.nu <= tol) {
    status = TerminationType::kConverged;
    message = "scaled gradient below scaled_gradient_tolerance at the start";
  }
  for (int it = 1; status == TerminationType::kMaxIterations && it <= options_.max_iterations;
       ++it) {
    const auto iter_start = Clock::now();
    const Eigen::VectorXd s = unit_scale();
    const Eigen::VectorXd inv_s = s.cwiseInverse();
    const internal::TrustRegionModel model(inv_s.asDiagonal() * here.fisher * inv_s.asDiagonal(),
                                           inv_s.cwiseProduct(here.g));
    if (!model.ok()) {
      status = TerminationType::kNumericalFailure;
      message = "the Fisher information is not usable (eigen-decomposition failed)";
      break;
    }
    if (radius <= 0.0) radius = std::min(model.GaussNewtonLength(), options_.max_trust_radius);
    Point trial;
    double rho = 0.0, predicted = 0.0, step_length = 0.0;
    bool accepted = false, have_derivatives = false, on_boundary = false;
    int evaluations = 0;
    while (!accepted) {
      const Eigen::VectorXd p = model.Step(radius, &predicted, &on_boundary);
      step_length = p.norm();
      if (!(predicted > 0.0)) {
        status = TerminationType::kStalled;
        message =
            "the model predicts no decrease (scaled gradient " + std::to_string(here.nu) + ")";
        break;
      }
      const Eigen::VectorXd step = inv_s.cwiseProduct(p);
      trial.x = here.x + step;
      bool ok;
      Eigen::VectorXd chosen;
      double chosen_cost, full_cost;
      if (can_split && evaluations == 0 && here.nu > kSplitMinScaledGradient &&
          BothPartsMove(p, groups) &&
          SplitStep(
              objective, here, step, groups, &chosen, &chosen_cost, &full_cost, &evaluations)) {
        // A part of the step is judged by the model's prediction there; the
        // full step stands when it is the lowest, or the model predicts no
        // decrease at the part.
        const double at_chosen =
            std::isfinite(chosen_cost)
                ? -(here.g.dot(chosen) + 0.5 * chosen.dot(here.fisher * chosen))
                : 0.0;
        trial.cost = full_cost;
        if (at_chosen > 0.0) {
          trial.x = here.x + chosen;
          trial.cost = chosen_cost;
          predicted = at_chosen;
          step_length = s.cwiseProduct(chosen).norm();
          on_boundary = false;
        }
        ok = true;
        speculate = false;  // its derivatives are evaluated once it is accepted
      } else if (speculate) {
        ++evaluations;
        ok = EvaluateAll(objective, &trial);
      } else {
        ++evaluations;
        ok =
            objective.Evaluate(trial.x, &trial.cost, nullptr, nullptr) && std::isfinite(trial.cost);
      }
      rho = ok ? (here.cost - trial.cost) / predicted : -std::numeric_limits<double>::infinity();
      if (rho < 0.25) {
        radius = 0.25 * step_length;
      } else if (rho > 0.75 && on_boundary) {
        radius = std::min(2.0 * radius, options_.max_trust_radius);
      }
      if (rho > kAcceptRatio) {
        accepted = true;
        have_derivatives = speculate;
        break;
      }
      speculate = false;  // after a rejection: cost-only trials
      if (++rejections_in_a_row >= options_.max_consecutive_rejections) {
        status = TerminationType::kStalled;
        message =
            "no decrease found in " + std::to_string(rejections_in_a_row) + " trial steps in a row";
        break;
      }
      if (radius < options_.min_trust_radius) {
        status = TerminationType::kStalled;
        message = "the trust region shrank below min_trust_radius without a decrease";
        break;
      }
    }
    if (!accepted) {
      // No decrease found: converged at the precision of the cost when the
      // decrease left in the model is below the cost's own rounding error
      // (see gauss_newton.h); otherwise the stall stands.
      const double floor = kCostRoundingFloor * std::max(std::abs(here.cost), 1.0);
      if (status == TerminationType::kStalled && 0.5 * here.nu * here.nu <= floor) {
        status = TerminationType::kConverged;
        std::ostringstream why;
        why << "no decrease found, and the decrease left (scaled gradient^2 / 2 = "
            << 0.5 * here.nu * here.nu << ") is below the rounding error of the cost (" << floor
            << "): converged at the precision of the cost";
        message = why.str();
      }
      break;
    }
    rejections_in_a_row = 0;
    // The cost fell much faster than the model predicted although the step
    // was not held back by the region: along the step the cost's curvature is
    // well below the Fisher information's (a misspecified model, or noise
    // parameters above their optimum, where Fisher scoring takes steps of a
    // fixed length and converges linearly). Then the exact quadratic of the
    // cost on the plane of this step u1 and the previous one u2 is fitted
    // from V and its gradient at x and the cost at x + u1, x + u2 and
    // x + u1 + u2 (two cost-only passes, far cheaper than one with
    // derivatives), and its minimiser is tried with one more. This is the
    // Fisher-preconditioned analogue of a conjugate-gradient step; without a
    // previous step only u1 is stretched.
    double extension = 1.0;
    const bool overshoots = rho < kShortenRatio && previous_rho < kShortenRatio;
    const bool extend = (rho > kExtendRatio || overshoots) && !on_boundary;
    previous_rho = rho;
    if (extend) {
      const Eigen::VectorXd u1 = trial.x - here.x;
      const bool plane = previous_step.size() == n;
      const Eigen::VectorXd u2 = plane ? previous_step : Eigen::VectorXd::Zero(n);
      auto cost_at = [&](const Eigen::VectorXd& xt, double* c) {
        ++evaluations;
        return objective.Evaluate(xt, c, nullptr, nullptr) && std::isfinite(*c);
      };
      const double s1 = here.g.dot(u1), s2 = here.g.dot(u2);
      const double h11 = 2.0 * (trial.cost - here.cost - s1);
      Eigen::Vector2d ab(h11 > 0.0 ? -s1 / h11 : kMaxExtension, 0.0);
      Point best = trial;
      double c2, c12;
      if (plane && cost_at(here.x + u2, &c2) && cost_at(here.x + u1 + u2, &c12)) {
        if (c12 < best.cost) {
          best.x = here.x + u1 + u2;
          best.cost = c12;
        }
        const double h22 = 2.0 * (c2 - here.cost - s2);
        const double h12 = c12 - here.cost - s1 - s2 - 0.5 * (h11 + h22);
        Eigen::Matrix2d H;
        H << h11, h12, h12, h22;
        if (h11 > 0.0 && H.determinant() > 0.0) ab = -H.inverse() * Eigen::Vector2d(s1, s2);
      }
      if (ab.cwiseAbs().maxCoeff() > kMaxExtension) ab *= kMaxExtension / ab.cwiseAbs().maxCoeff();
      if ((ab - Eigen::Vector2d(1.0, 0.0)).norm() > 0.25) {
        Point longer;
        longer.x = here.x + ab[0] * u1 + ab[1] * u2;
        if (cost_at(longer.x, &longer.cost) && longer.cost < best.cost) best = std::move(longer);
      }
      if (best.cost < trial.cost) {
        const double length = (best.x - here.x).norm() / u1.norm();
        trial = std::move(best);
        have_derivatives = false;
        extension = length;
        radius = std::min(std::max(radius, length * step_length), options_.max_trust_radius);
      }
    }
    if (!have_derivatives && !EvaluateAll(objective, &trial)) {
      status = TerminationType::kNumericalFailure;
      message = "the gradient or Fisher information cannot be evaluated at an accepted step";
      break;
    }
    // Evaluate the next trial point with its derivatives at once when it will
    // most likely be the next point: after a step the model predicted well,
    // unless an extension is likely to follow it.
    speculate = rho > 0.5 && !extend;
    const double change = here.cost - trial.cost;
    const double step_norm = (trial.x - here.x).norm();
    previous_step = trial.x - here.x;
    here = std::move(trial);
    IterationRecord rec;
    rec.iteration = it;
    rec.cost = here.cost;
    rec.cost_change = change;
    rec.gradient_norm = here.g.lpNorm<Eigen::Infinity>();
    rec.scaled_gradient = here.nu;
    rec.step_norm = step_norm;
    rec.step_size = extension;
    rec.ratio = rho;
    rec.trust_radius = radius;
    rec.line_search_evaluations = evaluations;
    rec.iteration_time_s = Seconds(iter_start, Clock::now());
    rec.total_time_s = Seconds(start, Clock::now());
    summary.records.push_back(rec);
    summary.iterations = it;
    if (log_) PrintIterationRow(*log_, rec);
    if (here.nu <= tol) {
      status = TerminationType::kConverged;
      message = "scaled gradient below scaled_gradient_tolerance";
      break;
    }
    small_steps_in_a_row =
        change <= options_.function_tolerance * std::abs(here.cost) ? small_steps_in_a_row + 1 : 0;
    if (small_steps_in_a_row >= options_.stall_iterations) {
      status = TerminationType::kStalled;
      message = std::to_string(small_steps_in_a_row) +
                " steps in a row lowered the cost by less than function_tolerance |cost|";
      break;
    }
  }
  *x = here.x;
  summary.final_cost = here.cost;
  summary.gradient_max_norm = here.g.lpNorm<Eigen::Infinity>();
  summary.scaled_gradient = here.nu;
  if (status == TerminationType::kStalled || status == TerminationType::kMaxIterations) {
    message += "; scaled gradient " + std::to_string(here.nu) + " above scaled_gradient_tolerance";
  }
  return finish(status, message);
}

}  // namespace pemcal
