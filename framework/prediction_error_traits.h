// How PredictionErrorCost (framework/prediction_error_cost.h) reads a
// definition and a sink: a trait for each optional member of the definition
// concept (MeasurementAt, Channels, ExtraProcessNoise) and of a sink (State,
// Predicted, the channel-taking call), and the single-model form of a
// definition as channel 0. Internal to the cost; the contract is in its header.
#ifndef PEMCAL_FRAMEWORK_PREDICTION_ERROR_TRAITS_H_
#define PEMCAL_FRAMEWORK_PREDICTION_ERROR_TRAITS_H_

#include <tuple>
#include <type_traits>
#include <utility>

#include "framework/eigen_types.h"

namespace pemcal {

namespace internal {
template <class Def, class System, class T, int M, class = void>
struct HasMeasurementAt : std::false_type {};
template <class Def, class System, class T, int M>
struct HasMeasurementAt<Def,
                        System,
                        T,
                        M,
                        std::void_t<decltype(std::declval<const Def&>().MeasurementAt(
                            std::declval<const System&>(), 0, std::declval<Vec<T, M>*>()))>>
    : std::true_type {};

template <class Def, class System, class = void>
struct HasChannels : std::false_type {};
template <class Def, class System>
struct HasChannels<
    Def,
    System,
    std::void_t<decltype(std::declval<const Def&>().Channels(std::declval<const System&>()))>>
    : std::true_type {};

template <class Def, class State, class = void>
struct HasExtraProcessNoise : std::false_type {};
template <class Def, class State>
struct HasExtraProcessNoise<Def,
                            State,
                            std::void_t<decltype(std::declval<const Def&>().ExtraProcessNoise(
                                0, std::declval<const State&>()))>> : std::true_type {};

template <class Sink, class State, class Cov, class = void>
struct TakesState : std::false_type {};
template <class Sink, class State, class Cov>
struct TakesState<Sink,
                  State,
                  Cov,
                  std::void_t<decltype(std::declval<Sink&>().State(
                      0, std::declval<const State&>(), std::declval<const Cov&>()))>>
    : std::true_type {};

template <class Sink, class State, class Cov, class = void>
struct TakesPredicted : std::false_type {};
template <class Sink, class State, class Cov>
struct TakesPredicted<Sink,
                      State,
                      Cov,
                      std::void_t<decltype(std::declval<Sink&>().Predicted(
                          0, std::declval<const State&>(), std::declval<const Cov&>()))>>
    : std::true_type {};

template <class Sink, class Inn, class = void>
struct TakesChannel : std::false_type {};
template <class Sink, class Inn>
struct TakesChannel<Sink,
                    Inn,
                    std::void_t<decltype(std::declval<Sink&>()(0, 0, std::declval<const Inn&>()))>>
    : std::true_type {};

/// sink(k, j, inn) when the sink takes the channel, else sink(k, inn).
template <class Sink, class Inn>
void Send(Sink& sink, int k, int j, const Inn& inn) {
  if constexpr (TakesChannel<Sink, Inn>::value) {
    sink(k, j, inn);
  } else {
    static_cast<void>(j);
    sink(k, inn);
  }
}

/// The single-model form of a definition as channel 0, available at every
/// sample: the same calls as the definition's own, in the same order.
template <class Def, class System, class T>
class SingleChannel {
 public:
  using Model = std::decay_t<decltype(std::declval<const System&>().measurement)>;
  static constexpr int kMeasDim = Model::kMeasDim;

  SingleChannel(const Def& def, const System& system) : def_(def), system_(system) {}
  bool Available(int /*k*/) const { return true; }
  decltype(auto) Measurement(int k) const { return def_.Measurement(k); }
  decltype(auto) ModelAt(int k, Vec<T, kMeasDim>* storage) const {
    if constexpr (HasMeasurementAt<Def, System, T, kMeasDim>::value) {
      return def_.MeasurementAt(system_, k, storage);
    } else {
      static_cast<void>(k);
      static_cast<void>(storage);
      return (system_.measurement);  // a reference: the parentheses keep it one
    }
  }
  decltype(auto) Noise(int k) const { return def_.template MeasurementNoise<T>(system_, k); }

 private:
  const Def& def_;
  const System& system_;
};
/// The definition's channels, or its single model as channel 0.
template <class Def, class System>
auto ChannelsOf(const Def& def, const System& system) {
  if constexpr (HasChannels<Def, System>::value) {
    return def.Channels(system);
  } else {
    using T = typename std::decay_t<decltype(system.process)>::Scalar;
    return std::make_tuple(SingleChannel<Def, System, T>(def, system));
  }
}

template <class Def>
using SystemOf = std::decay_t<decltype(std::declval<const Def&>().MakeSystem(
    static_cast<const double*>(nullptr)))>;
template <class Def>
using ChannelTuple =
    decltype(ChannelsOf(std::declval<const Def&>(), std::declval<const SystemOf<Def>&>()));
}  // namespace internal

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_PREDICTION_ERROR_TRAITS_H_
