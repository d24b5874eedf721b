// The magnetometer model's parameter vector: every accgyro block
// (models/accgyro/accgyro_blocks.h, offsets unchanged), then the
// magnetometer's (kMagnetometerBlocks), kNumParameters = 45 + 19 = 64:
//
//   [45, 54) magnetometer.gain_misalignment D_m (log unit): soft iron, scale,
//            non-orthogonality, misalignment to the body frame and the field
//            magnitude, in y_m = D_m R^T m_n + o_m
//   [54, 57) magnetometer.bias o_m (log unit): hard iron and offset
//   [57, 58) magnetometer.dip_angle delta (rad): m_n = (cos delta, 0, sin delta),
//            negative where the field points below the horizon
//   [58, 61) magnetometer.noise_log_sd: log of the Cholesky diagonal of Sigma_m
//   [61, 64) magnetometer.noise_cholesky_offdiag: L_m(1,0), L_m(2,0), L_m(2,1)
// The magnetometer keeps the unit of the log (uT, mG, counts...): D_m absorbs
// it, and the calibrated output D_m^-1 (y_m - o_m) is the field direction,
// of unit norm.
#ifndef PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_BLOCKS_H_
#define PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_BLOCKS_H_

#include "framework/block_table.h"
#include "models/accgyro/accgyro_blocks.h"

namespace pemcal {
namespace magnetometer {

inline constexpr const char* kBlockMagGain = "magnetometer.gain_misalignment";
inline constexpr const char* kBlockMagBias = "magnetometer.bias";
inline constexpr const char* kBlockDip = "magnetometer.dip_angle";
inline constexpr const char* kBlockMagNoiseSd = "magnetometer.noise_log_sd";
inline constexpr const char* kBlockMagNoiseOff = "magnetometer.noise_cholesky_offdiag";

inline constexpr BlockSpec kMagnetometerBlocks[] = {
    {kBlockMagGain,
     3,
     3,
     "log unit",
     "free by default; D_m in y_m = D_m R^T m_n + o_m (soft iron, scale, misalignment, |m|)"},
    {kBlockMagBias, 3, 1, "log unit", "free by default; o_m, hard iron and offset"},
    {kBlockDip,
     1,
     1,
     "rad",
     "free by default; delta in m_n = (cos delta, 0, sin delta), negative below the horizon"},
    {kBlockMagNoiseSd,
     3,
     1,
     "log(log unit)",
     "default: from the first rest; log of the Cholesky diagonal of Sigma_m",
     BlockKind::kNoise},
    {kBlockMagNoiseOff,
     3,
     1,
     "log unit",
     "default: from the first rest; Cholesky off-diagonal of Sigma_m",
     BlockKind::kNoise},
};

inline constexpr int kMagOffset = accgyro::kNumParameters;
inline constexpr int kMagGainOffset = kMagOffset + BlockOffset(kMagnetometerBlocks, kBlockMagGain);
inline constexpr int kMagBiasOffset = kMagOffset + BlockOffset(kMagnetometerBlocks, kBlockMagBias);
inline constexpr int kDipOffset = kMagOffset + BlockOffset(kMagnetometerBlocks, kBlockDip);
inline constexpr int kMagNoiseLogSdOffset =
    kMagOffset + BlockOffset(kMagnetometerBlocks, kBlockMagNoiseSd);
inline constexpr int kMagNoiseOffdiagOffset =
    kMagOffset + BlockOffset(kMagnetometerBlocks, kBlockMagNoiseOff);
inline constexpr int kNumParameters = kMagOffset + TotalSize(kMagnetometerBlocks);

}  // namespace magnetometer
}  // namespace pemcal

#endif  // PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_BLOCKS_H_
