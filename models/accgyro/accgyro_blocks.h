// The accgyro parameter vector theta (kNumParameters = 45), described once:
// every block in theta order with its shape, unit and `pemcal list` text.
// The offsets below, the layout, the names model.free accepts and the list
// all come from kAccGyroBlocks (framework/block_table.h); a new block is one
// line of the table (and its name constant).
//
//   [0, 9)   accelerometer.gain_misalignment D (dimensionless)
//   [9, 12)  accelerometer.bias b_a (m/s^2)
//   [12, 15) gyroscope.bias b_g (rad/s)
//   [15, 24) gyroscope.gain_misalignment G (dimensionless): y_g = G omega + b_g + v
//   [24, 27) accelerometer.noise_log_sd: log of the diagonal of L_a (Sigma_a = L_a L_a^T)
//   [27, 30) accelerometer.noise_cholesky_offdiag: L_a(1,0), L_a(2,0), L_a(2,1) (m/s^2)
//   [30, 33) gyroscope.noise_log_sd: log diag of L_g (Sigma_g = L_g L_g^T)
//   [33, 36) gyroscope.noise_cholesky_offdiag: L_g(1,0), L_g(2,0), L_g(2,1) (rad/s)
//   [36, 38) initial_tilt: roll/pitch correction (rad), navigation frame, of the
//            first part's initial attitude (used only when estimated)
//   [38, 41) accelerometer.lever_arm r (m, body frame): the accelerometer's
//            position relative to the centre of rotation (accgyro_model.h)
//   [41, 42) accelerometer.motion_noise_log_sd: log s_m (log m/s^2) of the
//            extra accelerometer noise s_m^2 I on the samples outside the
//            detected rests (what a hand's path adds; the estimated form of
//            motion_accel_sigma)
//   [42, 44) motion.acceleration_log_sd: log s_h, log s_v (log m/s^2), the
//            stationary s.d. of the body's acceleration, horizontal and
//            vertical, carried as filter states while it moves
//            (models/imu/body_motion.h)
//   [44, 45) motion.log_time_constant: log tau (log s), its correlation time
// The Cholesky parameterisation (framework/spd_parameters.h) keeps both
// covariances positive definite for every theta.
#ifndef PEMCAL_MODELS_ACCGYRO_ACCGYRO_BLOCKS_H_
#define PEMCAL_MODELS_ACCGYRO_ACCGYRO_BLOCKS_H_

#include "framework/block_table.h"

namespace pemcal {
namespace accgyro {

inline constexpr const char* kBlockGain = "accelerometer.gain_misalignment";
inline constexpr const char* kBlockAccBias = "accelerometer.bias";
inline constexpr const char* kBlockGyroBias = "gyroscope.bias";
inline constexpr const char* kBlockGyroGain = "gyroscope.gain_misalignment";
inline constexpr const char* kBlockAccNoiseSd = "accelerometer.noise_log_sd";
inline constexpr const char* kBlockAccNoiseOff = "accelerometer.noise_cholesky_offdiag";
inline constexpr const char* kBlockGyroNoiseSd = "gyroscope.noise_log_sd";
inline constexpr const char* kBlockGyroNoiseOff = "gyroscope.noise_cholesky_offdiag";
inline constexpr const char* kBlockTilt = "initial_tilt";
inline constexpr const char* kBlockLeverArm = "accelerometer.lever_arm";
inline constexpr const char* kBlockMotionNoise = "accelerometer.motion_noise_log_sd";
inline constexpr const char* kBlockBodyMotionSd = "motion.acceleration_log_sd";
inline constexpr const char* kBlockBodyMotionTime = "motion.log_time_constant";

inline constexpr BlockSpec kAccGyroBlocks[] = {
    {kBlockGain, 3, 3, "", "free by default; D in y_a = D R^T f + b_a"},
    {kBlockAccBias, 3, 1, "m/s^2", "free by default; b_a"},
    {kBlockGyroBias, 3, 1, "rad/s", "default: the rest mean; b_g in y_g = G omega + b_g"},
    {kBlockGyroGain,
     3,
     3,
     "",
     "default: identity; G; when free, D is held upper triangular (the frame gauge)"},
    {kBlockAccNoiseSd,
     3,
     1,
     "log(m/s^2)",
     "default: from the rests; log of the Cholesky diagonal of Sigma_a",
     BlockKind::kNoise},
    {kBlockAccNoiseOff,
     3,
     1,
     "m/s^2",
     "default: from the rests; Cholesky off-diagonal of Sigma_a",
     BlockKind::kNoise},
    {kBlockGyroNoiseSd,
     3,
     1,
     "log(rad/s)",
     "default: from the rests; log of the Cholesky diagonal of Sigma_g",
     BlockKind::kNoise},
    {kBlockGyroNoiseOff,
     3,
     1,
     "rad/s",
     "default: from the rests; Cholesky off-diagonal of Sigma_g",
     BlockKind::kNoise},
    {kBlockTilt,
     2,
     1,
     "rad",
     "default: from the first rest; roll/pitch correction of the initial attitude"},
    {kBlockLeverArm,
     3,
     1,
     "m",
     "body frame, default: 0; r, the accelerometer's offset from the centre of rotation: "
     "y_a = D (R^T f + dw/dt x r + w x (w x r)) + b_a"},
    {kBlockMotionNoise,
     1,
     1,
     "log(m/s^2)",
     "default: off; log s_m, extra accelerometer noise s_m^2 I outside the rests (the "
     "estimated motion_accel_sigma)",
     BlockKind::kNoise},
    {kBlockBodyMotionSd,
     2,
     1,
     "log(m/s^2)",
     "default: off; log s_h, log s_v: s.d. of the body's own acceleration (horizontal, "
     "vertical) while it moves, carried as filter states (a Gauss-Markov process; "
     "models/imu/body_motion.h)",
     BlockKind::kNoise},
    {kBlockBodyMotionTime,
     1,
     1,
     "log(s)",
     "default: log 0.3 s, used with motion.acceleration_log_sd; log tau, the correlation time "
     "of the body's acceleration",
     BlockKind::kNoise},
};

inline constexpr int kGainOffset = BlockOffset(kAccGyroBlocks, kBlockGain);
inline constexpr int kAccBiasOffset = BlockOffset(kAccGyroBlocks, kBlockAccBias);
inline constexpr int kGyroBiasOffset = BlockOffset(kAccGyroBlocks, kBlockGyroBias);
inline constexpr int kGyroGainOffset = BlockOffset(kAccGyroBlocks, kBlockGyroGain);
inline constexpr int kAccNoiseLogSdOffset = BlockOffset(kAccGyroBlocks, kBlockAccNoiseSd);
inline constexpr int kAccNoiseOffdiagOffset = BlockOffset(kAccGyroBlocks, kBlockAccNoiseOff);
inline constexpr int kGyroNoiseLogSdOffset = BlockOffset(kAccGyroBlocks, kBlockGyroNoiseSd);
inline constexpr int kGyroNoiseOffdiagOffset = BlockOffset(kAccGyroBlocks, kBlockGyroNoiseOff);
inline constexpr int kTiltOffset = BlockOffset(kAccGyroBlocks, kBlockTilt);
inline constexpr int kLeverArmOffset = BlockOffset(kAccGyroBlocks, kBlockLeverArm);
inline constexpr int kMotionNoiseOffset = BlockOffset(kAccGyroBlocks, kBlockMotionNoise);
inline constexpr int kBodyMotionSdOffset = BlockOffset(kAccGyroBlocks, kBlockBodyMotionSd);
inline constexpr int kBodyMotionTimeOffset = BlockOffset(kAccGyroBlocks, kBlockBodyMotionTime);
inline constexpr int kNumParameters = TotalSize(kAccGyroBlocks);

}  // namespace accgyro
}  // namespace pemcal

#endif  // PEMCAL_MODELS_ACCGYRO_ACCGYRO_BLOCKS_H_
