// The prediction-error (negative log-likelihood) cost of a state-space model,
// evaluated by running the generic EKF over every part of a sequence:
//
//   V(theta) = 1/2 sum_t ( e_t^T S_t^-1 e_t + log det S_t )
//
// with e_t the innovation from the predicted state and S_t its covariance
// (Ljung; Astrom 1980). Note the 1/2 on log det S: only this form is the
// negative log-likelihood (docs/theory.md section 2). The constant
// (m N / 2) log(2 pi) is left out.
//
// Templated on the scalar T so that ceres::Jet differentiates the whole
// filter. A `Sink` sees every innovation (k, Innovation<T, m>) in time order;
// the Fisher-information and diagnostics sinks use it. Nothing is stored per
// sample here: memory is O(1) in the number of samples.
//
// Definition concept (the model plugin's side):
//   int NumParameters() const;              // size of theta
//   int NumParts() const;  SampleRange Part(int p) const;
//   const EkfOptions& ekf_options() const;
//   template <typename T> System<T> MakeSystem(const T* theta) const;
//     // System<T> has members `process` (ProcessModel) and `measurement`
//     // (MeasurementModel), see framework/ekf.h
//   template <typename T> bool InitialState(int part, const System<T>& s,
//       State* x0, Cov* P0) const;
//   template <typename T> Mat<T, m, m> MeasurementNoise(const System<T>& s, int k) const;
//   Vec<double, m> Measurement(int k) const;
//   Vec<double, u> Input(int k) const;
//   double Period(int k) const;             // t[k+1] - t[k]
//   Optional: template <typename T> Model MeasurementAt(const System<T>& s,
//       int k, Vec<T, m>* storage) const;
//     // the measurement model of sample k when it varies per sample (a
//     // term that depends on the sample's inputs); `storage` lives for the
//     // update. Without it every sample uses s.measurement.
//   template <typename T, class Sink> bool AuxiliaryCost(const System<T>& s,
//       T* cost, Sink& sink) const;
//     // terms of the likelihood outside the filter (e.g. samples known to be
//     // at rest); adds to *cost and passes each term, as an Innovation with
//     // its own S, to sink.Auxiliary(k, innovation)
//
// A Sink has operator()(k, Innovation) for the filter's innovations and
// Auxiliary(k, Innovation) for the auxiliary terms.
#ifndef PEMCAL_FRAMEWORK_PREDICTION_ERROR_COST_H_
#define PEMCAL_FRAMEWORK_PREDICTION_ERROR_COST_H_

#include <memory>
#include <type_traits>
#include <utility>

#include "framework/ekf.h"
#include "framework/scalar.h"
#include "framework/sequence.h"

namespace pemcal {

/// A sink that ignores the innovations.
struct NullSink {
  template <typename T, int M>
  void operator()(int /*k*/, const Innovation<T, M>& /*innovation*/) {}
  template <typename T, int M>
  void Auxiliary(int /*k*/, const Innovation<T, M>& /*innovation*/) {}
};

namespace internal {
template <class Def, class System, class T, int M, class = void>
struct HasMeasurementAt : std::false_type {};
template <class Def, class System, class T, int M>
struct HasMeasurementAt<Def, System, T, M,
                        std::void_t<decltype(std::declval<const Def&>().MeasurementAt(
                            std::declval<const System&>(), 0, std::declval<Vec<T, M>*>()))>>
    : std::true_type {};
}  // namespace internal

template <class Definition>
class PredictionErrorCost {
 public:
  /// Size of the filter's innovations (the measurement model's kMeasDim).
  static constexpr int kMeasurementDim = std::decay_t<decltype(
      std::declval<const Definition&>().MakeSystem(static_cast<const double*>(nullptr))
          .measurement)>::kMeasDim;

  explicit PredictionErrorCost(std::shared_ptr<const Definition> definition)
      : def_(std::move(definition)) {}

  int NumParameters() const { return def_->NumParameters(); }
  const Definition& definition() const { return *def_; }

  /// V(theta) into *cost. Returns false when the filter cannot be evaluated
  /// at theta (S not positive definite, a non-finite value or derivative).
  template <typename T, class Sink>
  bool Evaluate(const T* theta, T* cost, Sink& sink) const {
    const auto system = def_->MakeSystem(theta);
    using System = std::decay_t<decltype(system)>;
    using Process = std::decay_t<decltype(system.process)>;
    using Measurement = std::decay_t<decltype(system.measurement)>;
    constexpr int kM = Measurement::kMeasDim;
    *cost = T(0);
    for (int p = 0; p < def_->NumParts(); ++p) {
      typename Process::State x0;
      Mat<T, Process::kTangentDim, Process::kTangentDim> P0;
      if (!def_->InitialState(p, system, &x0, &P0)) return false;
      ErrorStateEkf<Process> ekf(system.process, def_->ekf_options());
      ekf.Reset(x0, P0);
      const SampleRange r = def_->Part(p);
      for (int k = r.begin; k < r.end; ++k) {
        Innovation<T, kM> inn;
        bool updated;
        if constexpr (internal::HasMeasurementAt<Definition, System, T, kM>::value) {
          Vec<T, kM> storage;
          updated = ekf.Update(def_->MeasurementAt(system, k, &storage), def_->Measurement(k),
                               def_->template MeasurementNoise<T>(system, k), &inn);
        } else {
          updated = ekf.Update(system.measurement, def_->Measurement(k),
                               def_->template MeasurementNoise<T>(system, k), &inn);
        }
        if (!updated) return false;
        *cost += T(0.5) * (inn.mahalanobis2 + inn.log_det_S);
        sink(k, inn);
        if (k + 1 < r.end) ekf.Predict(def_->Input(k), def_->Period(k));
      }
    }
    static_cast<void>(sizeof(System));
    if (!def_->AuxiliaryCost(system, cost, sink)) return false;
    return IsFiniteAll(*cost);
  }

  template <typename T>
  bool Evaluate(const T* theta, T* cost) const {
    NullSink sink;
    return Evaluate(theta, cost, sink);
  }

 private:
  std::shared_ptr<const Definition> def_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_PREDICTION_ERROR_COST_H_
