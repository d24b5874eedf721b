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
//   template <typename T> std::optional<Cov> ExtraProcessNoise(int k,
//       const State& x) const;
//     // process noise beyond the process model's for the step k -> k + 1
//     // (e.g. where an input sample is known to be wrong by an unknown
//     // amount), given the predicted state x; empty: none (nothing is
//     // built on the steps without). Added to P.
//   template <typename T, class Sink> bool AuxiliaryCost(const System<T>& s,
//       T* cost, Sink& sink) const;
//     // terms of the likelihood outside the filter (e.g. samples known to be
//     // at rest); adds to *cost and passes each term, as an Innovation with
//     // its own S, to sink.Auxiliary(k, innovation)
//
// Several measurement models (optional): a Definition whose sensors are not
// one stacked vector at every sample (a magnetometer beside the
// accelerometer, a sensor at a lower rate, a column with gaps) instead gives
//   template <typename T> auto Channels(const System<T>& s) const;
//     // a std::tuple of channel objects, one per measurement model, each
//     //   static constexpr int kMeasDim;           // m_j
//     //   bool Available(int k) const;             // sample k has this sensor
//     //   Vec<double, m_j> Measurement(int k) const;
//     //   Model ModelAt(int k, Vec<T, m_j>* storage) const;  // Predict, H
//     //   Mat<T, m_j, m_j> Noise(int k) const;
//     // which may refer to s and to the definition (both outlive the pass).
// At sample k every available channel is updated in tuple order, each with
// the exact likelihood of its own innovation given the ones before it: for
// independent measurement noises the sum over the channels is the
// log-likelihood of the stacked measurement (docs/theory.md section 2,
// "Several measurement models per step").
// Without Channels the single model above is channel 0, at every sample.
//
// Held runs (optional, framework/held_runs.h): a definition with
//   int HeldRunEnd(int k) const;
//     // the end e > k of the run of samples k..e-1 over which the state is
//     // held (Period(i) = 0 for i in [k, e-1)) and whose measurement model
//     // and noise are those of sample k; k + 1 when there is none
// has each such run entered through its mean and scatter, after the first
// EkfOptions::rest_batching_prefix samples of the run are updated one by one,
// when EkfOptions::rest_batching is on, the definition has one measurement
// model, and the sink takes batches (HeldScatter). Other sinks see every
// sample. For a linear model the two are the same likelihood.
//
// A Sink has operator()(k, Innovation) for the filter's innovations, or
// operator()(k, j, Innovation) to also receive the channel j, and
// Auxiliary(k, Innovation) for the auxiliary terms. A sink with
// State(k, state, P) also sees the filtered state of every sample after its
// updates (the attitude output); it should not take held batches
// (HeldScatter): the samples of a batch are not seen one by one. A sink
// with Predicted(k, state, P) also sees the state of sample k predicted from
// sample k - 1, before k's updates (the smoother's input); not called for
// the first sample of a part.
#ifndef PEMCAL_FRAMEWORK_PREDICTION_ERROR_COST_H_
#define PEMCAL_FRAMEWORK_PREDICTION_ERROR_COST_H_

#include <algorithm>
#include <memory>
#include <optional>
#include <tuple>
#include <type_traits>
#include <utility>

#include "framework/ekf.h"
#include "framework/held_runs.h"
#include "framework/prediction_error_traits.h"
#include "framework/scalar.h"
#include "framework/sequence.h"
#include "framework/simd.h"

namespace pemcal {

/// A sink that ignores the innovations.
struct NullSink {
  template <typename T, int M>
  void operator()(int /*k*/, const Innovation<T, M>& /*innovation*/) {}
  template <typename T, int M>
  void Auxiliary(int /*k*/, const Innovation<T, M>& /*innovation*/) {}
  template <typename T, int M>
  void HeldScatter(int /*k*/, int /*count*/, const Innovation<T, M>& /*noise*/) {}
};

// The definition's optional members are found by the traits of
// framework/prediction_error_traits.h.

template <class Definition>
class PredictionErrorCost {
 public:
  /// Size of the innovations of channel 0 (the single measurement model's
  /// kMeasDim, or the first channel's).
  static constexpr int kMeasurementDim =
      std::tuple_element_t<0, internal::ChannelTuple<Definition>>::kMeasDim;
  /// Number of measurement models (channels).
  static constexpr int kNumChannels =
      static_cast<int>(std::tuple_size_v<internal::ChannelTuple<Definition>>);

  explicit PredictionErrorCost(std::shared_ptr<const Definition> definition)
      : def_(std::move(definition)) {}

  int NumParameters() const { return def_->NumParameters(); }
  const Definition& definition() const { return *def_; }

  /// V(theta) into *cost. Returns false when the filter cannot be evaluated
  /// at theta (S not positive definite, a non-finite value or derivative).
  template <typename T, class Sink>
  bool Evaluate(const T* theta, T* cost, Sink& sink) const {
    const auto system = def_->MakeSystem(theta);
    using Process = std::decay_t<decltype(system.process)>;
    const auto channels = internal::ChannelsOf(*def_, system);
    *cost = T(0);
    for (int p = 0; p < def_->NumParts(); ++p) {
      typename Process::State x0;
      Mat<T, Process::kTangentDim, Process::kTangentDim> P0;
      if (!def_->InitialState(p, system, &x0, &P0)) return false;
      ErrorStateEkf<Process> ekf(system.process, def_->ekf_options());
      ekf.Reset(x0, P0);
      const SampleRange r = def_->Part(p);
      // Samples before this one belong to a run already found too short to
      // batch (any run starting inside it ends where it ends): no new scan.
      int unbatched_until = r.begin;
      for (int k = r.begin; k < r.end;) {
        if constexpr (kBatchesHeldRuns<T, Sink>) {
          if (def_->ekf_options().rest_batching && k >= unbatched_until) {
            const int end = std::min(def_->HeldRunEnd(k), r.end);
            const int batch_begin = k + std::max(0, def_->ekf_options().rest_batching_prefix);
            if (end - batch_begin >= 2) {
              // The prefix one by one (the steps inside are held: no predictions).
              for (; k < batch_begin; ++k) {
                if (!UpdateChannel(std::get<0>(channels), 0, k, &ekf, cost, sink)) return false;
              }
              if (!UpdateHeldRun(std::get<0>(channels), batch_begin, end, &ekf, cost, sink)) {
                return false;
              }
              k = end;
              if (k < r.end) Predict(k - 1, &ekf);
              continue;
            }
            unbatched_until = end;
          }
        }
        const bool updated = std::apply(
            [&](const auto&... channel) {
              int j = 0;
              // Left to right: channel 0 first; stops at the first failure.
              return (UpdateChannel(channel, j++, k, &ekf, cost, sink) && ...);
            },
            channels);
        if (!updated) return false;
        using Ekf = decltype(ekf);
        if constexpr (internal::TakesState<Sink, typename Ekf::State, typename Ekf::Cov>::value) {
          sink.State(k, ekf.state(), ekf.covariance());  // filtered: after every update of k
        }
        if (k + 1 < r.end) {
          Predict(k, &ekf);
          if constexpr (internal::TakesPredicted<Sink, typename Ekf::State, typename Ekf::Cov>::
                            value) {
            sink.Predicted(k + 1, ekf.state(), ekf.covariance());
          }
        }
        ++k;
      }
    }
    if (!def_->AuxiliaryCost(system, cost, sink)) return false;
    return IsFiniteAll(*cost);
  }

  template <typename T>
  bool Evaluate(const T* theta, T* cost) const {
    NullSink sink;
    return Evaluate(theta, cost, sink);
  }

 private:
  // The time update k -> k + 1, with the definition's extra process noise.
  template <class Ekf>
  void Predict(int k, Ekf* ekf) const {
    ekf->Predict(def_->Input(k), def_->Period(k));
    if constexpr (internal::HasExtraProcessNoise<Definition, typename Ekf::State>::value) {
      if (const auto Q = def_->ExtraProcessNoise(k, ekf->state())) ekf->AddProcessNoise(*Q);
    }
  }

  // One channel's update at sample k when it is available there.
  template <class Channel, class Ekf, typename T, class Sink>
  static bool UpdateChannel(const Channel& channel, int j, int k, Ekf* ekf, T* cost, Sink& sink) {
    if (!channel.Available(k)) return true;
    constexpr int kM = Channel::kMeasDim;
    Innovation<T, kM> inn;
    if (!UpdateWith(channel, k, ekf, &inn)) return false;
    *cost += T(0.5) * (inn.mahalanobis2 + inn.log_det_S);
    internal::Send(sink, k, j, inn);
    return true;
  }

  // The measurement model and noise of sample k (per-sample terms such as
  // the lever arm's are dual-number work of their own) and the filter's
  // update with them; flattened, with an AVX2 twin, like the update itself
  // (framework/ekf.h, framework/simd.h).
  template <class Channel, class Ekf, typename T, int kM>
  static bool UpdateWith(const Channel& channel, int k, Ekf* ekf, Innovation<T, kM>* inn) {
    if constexpr (ekf_internal::kFlattenAvx2<T>) {
      if (simd::Avx2Enabled()) return UpdateWithAvx2(channel, k, ekf, inn);
    }
    if constexpr (ekf_internal::kFlatten<T>) {
      return UpdateWithFlat(channel, k, ekf, inn);
    } else {
      return UpdateWithImpl(channel, k, ekf, inn);
    }
  }
  template <class Channel, class Ekf, typename T, int kM>
  PEMCAL_FLATTEN static bool UpdateWithFlat(const Channel& channel,
                                            int k,
                                            Ekf* ekf,
                                            Innovation<T, kM>* inn) {
    return UpdateWithImpl(channel, k, ekf, inn);
  }
  template <class Channel, class Ekf, typename T, int kM>
  PEMCAL_FLATTEN_AVX2 static bool UpdateWithAvx2(const Channel& channel,
                                                 int k,
                                                 Ekf* ekf,
                                                 Innovation<T, kM>* inn) {
    return UpdateWithImpl(channel, k, ekf, inn);
  }
  template <class Channel, class Ekf, typename T, int kM>
  static bool UpdateWithImpl(const Channel& channel, int k, Ekf* ekf, Innovation<T, kM>* inn) {
    Vec<T, kM> storage;
    return ekf->Update(channel.ModelAt(k, &storage), channel.Measurement(k), channel.Noise(k), inn);
  }

  // Whether passes with this scalar and sink enter held runs in batches.
  template <typename T, class Sink>
  static constexpr bool kBatchesHeldRuns =
      internal::HasHeldRuns<Definition>::value&& kNumChannels == 1 &&
      internal::TakesHeldBatches<Sink, T, kMeasurementDim>::value;

  // Samples [begin, end) of a held run as one update with their mean and
  // R / n, plus the deviation terms (framework/held_runs.h).
  template <class Channel, class Ekf, typename T, class Sink>
  static bool UpdateHeldRun(
      const Channel& channel, int begin, int end, Ekf* ekf, T* cost, Sink& sink) {
    static_assert(ekf_internal::HoldsAtZeroPeriod<typename Ekf::Process>::value,
                  "held runs need a process model that holds its state at dt = 0");
    constexpr int kM = Channel::kMeasDim;
    const SampleMoments<kM> moments =
        MomentsOf<kM>(begin, end, [&](int i) { return Vec<double, kM>(channel.Measurement(i)); });
    const Mat<T, kM, kM> R = channel.Noise(begin);
    const Mat<T, kM, kM> R_mean = R * T(1.0 / moments.count);
    Innovation<T, kM> inn;
    Vec<T, kM> storage;
    if (!ekf->Update(channel.ModelAt(begin, &storage), moments.mean, R_mean, &inn)) return false;
    *cost += T(0.5) * (inn.mahalanobis2 + inn.log_det_S);
    internal::Send(sink, begin, 0, inn);
    Innovation<T, kM> noise;
    if (!AddScatterTerm<T, kM>(moments, R, cost, &noise)) return false;
    sink.HeldScatter(begin, moments.count - 1, noise);
    return true;
  }

  std::shared_ptr<const Definition> def_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_PREDICTION_ERROR_COST_H_
