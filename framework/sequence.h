// A recorded (or simulated) inertial log and its loading from CSV.
//
// Units inside pemcal are SI: seconds, m/s^2 (accelerometer), rad/s
// (gyroscope), and the magnetometer's own unit (its scale is estimated).
// Sample k has time t[k], accelerometer acc[k], gyroscope gyro[k] and, when
// the log has one, magnetometer mag[k], all in the sensor (body) frame.
//
// A log may consist of several parts separated by time jumps (a gap larger
// than `gap_factor` times the median sampling period) or by a non-positive
// step; each part is filtered on its own and all parts share the parameters.
#ifndef PEMCAL_FRAMEWORK_SEQUENCE_H_
#define PEMCAL_FRAMEWORK_SEQUENCE_H_

#include <map>
#include <string>
#include <vector>

#include "framework/eigen_types.h"

namespace pemcal {

/// A contiguous range [begin, end) of sample indices.
struct SampleRange {
  int begin = 0;
  int end = 0;
  int size() const { return end - begin; }
};

/// Units of the numbers in a log file; each is the factor to SI.
struct DataUnits {
  double time_to_s = 1.0;          ///< s: 1; ms: 1e-3; us: 1e-6; ns: 1e-9
  double acc_to_mps2 = 1.0;        ///< m/s^2: 1; g: the configured gravity
  double gyro_to_radps = 1.0;      ///< rad/s: 1; deg/s: pi/180
  std::string acc_name = "m/s^2";  ///< as configured: a name or a factor's text
  std::string gyro_name = "rad/s";
  std::string time_name = "s";
  bool time_explicit = false;  ///< false: s for plain CSV, ns for EuRoC
};

struct Sequence {
  std::string source;  ///< file the samples came from (for messages)
  std::vector<double> t;
  std::vector<Eigen::Vector3d> acc;
  std::vector<Eigen::Vector3d> gyro;
  std::vector<Eigen::Vector3d> mag;  ///< empty when the log has no magnetometer
  std::vector<SampleRange> parts;    ///< at least one part when size() > 0
  /// The units the file was read in (factors already applied to the
  /// samples; kept for the unit checks' messages). SI for simulated logs.
  DataUnits units;

  int size() const { return static_cast<int>(t.size()); }
  bool has_magnetometer() const { return !mag.empty(); }
  /// Seconds from the log's first sample to sample k: the time messages
  /// give (logs stamped from boot or the epoch start far from 0).
  double Elapsed(int k) const { return t[k] - t.front(); }
  /// Median of t[k+1] - t[k] within parts (s).
  double MedianPeriod() const;
  /// Splits into parts wherever the step exceeds gap_factor * median period.
  void SplitParts(double gap_factor);
  /// The first n samples (all when n >= size()), parts clipped to them.
  Sequence Head(int n) const;
};

struct LoadOptions {
  DataUnits units;
  double gap_factor = 5.0;
  /// pemcal's column name (t, ax, ..., mz) -> the log header's name for it
  /// (`data.columns`); a name not in the map is looked up as itself. With a
  /// map the header is read as a plain CSV even if it starts with
  /// '#timestamp'.
  std::map<std::string, std::string> columns;
};

/// Loads a CSV log: fields separated by commas or, when the header line has
/// no comma, by tabs or by semicolons (one of them; numbers always with a
/// decimal point). Two layouts are recognised by the header line:
///  * plain: columns t, ax, ay, az, gx, gy, gz (and optionally mx, my, mz),
///    found by name (or by the name options.columns maps them to) in any
///    order; extra columns are ignored;
///  * EuRoC/ASL: "#timestamp [ns],w_RS_S_x [rad s^-1],...,a_RS_S_x [m s^-2],...".
/// Throws Error naming the file, line and column for: a missing file, a
/// folder, an empty file, a header without samples, missing or duplicated
/// columns, a line with more or fewer fields than the header, non-numeric,
/// NaN or infinite values, and non-increasing timestamps. Accepted as they
/// are: Windows (CRLF) line ends, a UTF-8 byte order mark, blank lines.
Sequence LoadSequence(const std::string& path, const LoadOptions& options);

/// Writes a plain CSV log (t, ax..az, gx..gz[, mx..mz]) with 17 significant
/// digits, atomically (see WriteFileAtomically).
void SaveSequence(const Sequence& seq, const std::string& path);

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_SEQUENCE_H_
