// Cost -> Objective by finite differences: the poster's original variant
// (numerical derivatives), kept for cross-checks and side-by-side runs.
//
//  * gradient: central differences, 2n cost passes, step h_i = h max(1,|x_i|);
//  * curvature: the same Fisher form as the autodiff objective, from
//    forward-difference sensitivities of e_t and S_t (n + 1 passes). This
//    stores e_t and S_t of every pass: memory O(N n), unlike the autodiff
//    path (O(1) in N) — fine for the logs it is meant for.
#ifndef PEMCAL_FRAMEWORK_NUMERIC_DIFF_OBJECTIVE_H_
#define PEMCAL_FRAMEWORK_NUMERIC_DIFF_OBJECTIVE_H_

#include <Eigen/Cholesky>
#include <cmath>
#include <memory>
#include <vector>

#include "framework/ekf.h"
#include "framework/objective.h"
#include "framework/parameter_layout.h"
#include "framework/prediction_error_cost.h"

namespace pemcal {

/// Records e_t and S_t (double) of one pass, flattened per innovation: each
/// innovation adds its size M to `sizes` and M + M*M numbers to `values`.
/// Innovations of several sizes may follow each other (a 3-D filter update,
/// a 1-D or 6-D auxiliary term).
/// A held run's deviation terms (framework/held_runs.h) are recorded with
/// their count as weight.
struct RecordingSink {
  std::vector<int> sizes;
  std::vector<double> weights;
  std::vector<double> values;
  template <int M>
  void Auxiliary(int k, const Innovation<double, M>& inn) {
    (*this)(k, inn);
  }
  template <int M>
  void HeldScatter(int k, int count, const Innovation<double, M>& noise) {
    (*this)(k, noise);
    weights.back() = count;
  }
  template <int M>
  void operator()(int /*k*/, const Innovation<double, M>& inn) {
    sizes.push_back(M);
    weights.push_back(1.0);
    for (int a = 0; a < M; ++a) values.push_back(inn.e[a]);
    for (int a = 0; a < M; ++a) {
      for (int b = 0; b < M; ++b) values.push_back(inn.S(a, b));
    }
  }
};

template <class Cost>
class NumericDiffObjective : public Objective {
 public:
  NumericDiffObjective(std::shared_ptr<const Cost> cost,
                       ParameterLayout layout,
                       double relative_step = 1e-5)
      : cost_(std::move(cost)),
        layout_(std::move(layout)),
        free_(layout_.FreeIndices()),
        h_(relative_step) {}

  int NumParameters() const override { return static_cast<int>(free_.size()); }
  std::vector<int> StepGroups() const override { return layout_.FreeEntryGroups(); }

  bool Evaluate(const Eigen::VectorXd& x,
                double* cost,
                Eigen::VectorXd* gradient,
                Eigen::MatrixXd* fisher) const override {
    Count(gradient != nullptr, fisher != nullptr);
    const int n = NumParameters();
    if (!CostAt(x, cost)) return false;
    if (gradient) {
      gradient->resize(n);
      for (int i = 0; i < n; ++i) {
        const double h = Step(x[i]);
        Eigen::VectorXd xp = x, xm = x;
        xp[i] += h;
        xm[i] -= h;
        double vp, vm;
        if (!CostAt(xp, &vp) || !CostAt(xm, &vm)) return false;
        (*gradient)[i] = (vp - vm) / (2.0 * h);
      }
    }
    if (fisher) return Curvature(x, fisher);
    return true;
  }

 private:
  double Step(double xi) const { return h_ * std::max(1.0, std::abs(xi)); }

  bool CostAt(const Eigen::VectorXd& x, double* v) const {
    const Eigen::VectorXd theta = layout_.Expand(x);
    return cost_->Evaluate(theta.data(), v);
  }

  bool Record(const Eigen::VectorXd& x, RecordingSink* sink) const {
    const Eigen::VectorXd theta = layout_.Expand(x);
    double v;
    return cost_->Evaluate(theta.data(), &v, *sink);
  }

  bool Curvature(const Eigen::VectorXd& x, Eigen::MatrixXd* fisher) const {
    const int n = NumParameters();
    RecordingSink base;
    if (!Record(x, &base)) return false;
    std::vector<RecordingSink> perturbed(n);
    std::vector<double> steps(n);
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd xp = x;
      steps[i] = Step(x[i]);
      xp[i] += steps[i];
      if (!Record(xp, &perturbed[i])) return false;
    }
    // The perturbed passes must see the same innovations, size by size.
    for (const RecordingSink& p : perturbed) {
      if (p.sizes != base.sizes) return false;
    }
    fisher->setZero(n, n);
    std::size_t offset = 0;
    for (std::size_t t = 0; t < base.sizes.size(); ++t) {
      const int M = base.sizes[t];
      const int K = M + M * (M + 1) / 2;
      Eigen::MatrixXd G(K, n), dS(M, M);
      Eigen::VectorXd de(M);
      const double* b = &base.values[offset];
      const Eigen::Map<const Eigen::MatrixXd> S(b + M, M, M);
      const Eigen::LLT<Eigen::MatrixXd> llt(S);
      if (llt.info() != Eigen::Success) return false;  // S not positive definite
      const Eigen::MatrixXd L = llt.matrixL();
      for (int i = 0; i < n; ++i) {
        const double* p = &perturbed[i].values[offset];
        for (int a = 0; a < M; ++a) de[a] = (p[a] - b[a]) / steps[i];
        for (int a = 0; a < M * M; ++a) dS.data()[a] = (p[M + a] - b[M + a]) / steps[i];
        G.col(i).head(M) = L.triangularView<Eigen::Lower>().solve(de);
        const Eigen::MatrixXd X = L.triangularView<Eigen::Lower>().solve(dS);
        const Eigen::MatrixXd A = L.triangularView<Eigen::Lower>().solve(X.transpose());
        int row = M;
        for (int a = 0; a < M; ++a) G(row++, i) = std::sqrt(0.5) * A(a, a);
        for (int a = 0; a < M; ++a) {
          for (int c = 0; c < a; ++c) G(row++, i) = A(a, c);
        }
      }
      fisher->noalias() += base.weights[t] * (G.transpose() * G);
      offset += static_cast<std::size_t>(M + M * M);
    }
    return fisher->allFinite();
  }

  std::shared_ptr<const Cost> cost_;
  ParameterLayout layout_;
  std::vector<int> free_;
  double h_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_NUMERIC_DIFF_OBJECTIVE_H_
