// A linear toy for framework tests: x = (p, v), constant velocity driven by
// white acceleration noise of intensity kToyQ, held at dt = 0; and a 2-D
// sensor y = (g p + b, v). Linear and Gaussian, so the EKF is the Kalman
// filter and identities of the likelihood hold to rounding.
#ifndef PEMCAL_TESTS_FRAMEWORK_CONSTANT_VELOCITY_TOY_H_
#define PEMCAL_TESTS_FRAMEWORK_CONSTANT_VELOCITY_TOY_H_

#include "framework/eigen_types.h"

namespace pemcal {
namespace testing {

inline constexpr double kToyQ = 0.5;  // acceleration noise intensity

template <typename T>
struct CvProcess {
  using Scalar = T;
  using State = Vec<T, 2>;
  static constexpr int kTangentDim = 2;
  static constexpr int kInputDim = 1;
  static constexpr bool kHoldsAtZeroPeriod = true;  // F = I, Q = 0 at dt = 0 anyway
  State Propagate(const State& x,
                  const Vec<double, 1>& /*u*/,
                  double dt,
                  Mat<T, 2, 2>* F,
                  Mat<T, 2, 2>* Q) const {
    const double q = kToyQ;
    *F << T(1), T(dt), T(0), T(1);
    *Q << T(q * dt * dt * dt / 3), T(q * dt * dt / 2), T(q * dt * dt / 2), T(q * dt);
    return State(x[0] + x[1] * dt, x[1]);
  }
  State Retract(const State& x, const Vec<T, 2>& dx) const { return x + dx; }
};

template <typename T>
struct PositionVelocitySensor {
  static constexpr int kMeasDim = 2;
  T g, b;
  Vec<T, 2> Predict(const Vec<T, 2>& x, Mat<T, 2, 2>* H) const {
    *H << g, T(0), T(0), T(1);
    return Vec<T, 2>(g * x[0] + b, x[1]);
  }
};

}  // namespace testing
}  // namespace pemcal

#endif  // PEMCAL_TESTS_FRAMEWORK_CONSTANT_VELOCITY_TOY_H_
