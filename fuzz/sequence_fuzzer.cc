// libFuzzer target for the log reader (framework/sequence.h, LoadSequence).
//
// The input is the whole content of a log file (plain CSV or EuRoC). The
// reader takes a path, so every input is written to one temporary file of
// this process and read back twice: with the default options and with
// converted units (ms, g, deg/s) and the smallest gap factor.
//
// Expected outcomes: a Sequence, or a pemcal::Error whose message starts with
// the file's path. Findings: any other exception, a crash, a sanitizer
// report, or a Sequence that breaks what sequence.h promises (equal lengths,
// finite SI values, strictly increasing time, parts that tile the samples).
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <typeinfo>

#include "framework/error.h"
#include "framework/sequence.h"

namespace {

[[noreturn]] void Finding(const std::string& what) {
  std::fprintf(stderr, "sequence_fuzzer: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

// One temporary file per process (removed at exit), rewritten per input.
class TempLog {
 public:
  TempLog() {
    const char* dir = std::getenv("TMPDIR");
    std::string pattern = std::string(dir && *dir ? dir : "/tmp") + "/pemcal_fuzz_XXXXXX";
    fd_ = ::mkstemp(&pattern[0]);
    if (fd_ < 0) Finding("cannot create a temporary file from " + pattern);
    path_ = pattern;
  }
  ~TempLog() {
    ::close(fd_);
    ::unlink(path_.c_str());
  }
  const std::string& Write(const std::uint8_t* data, std::size_t size) {
    if (::ftruncate(fd_, 0) != 0) Finding("cannot truncate " + path_);
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::pwrite(fd_, data + done, size - done, static_cast<off_t>(done));
      if (n <= 0) Finding("cannot write " + path_);
      done += static_cast<std::size_t>(n);
    }
    return path_;
  }

 private:
  int fd_ = -1;
  std::string path_;
};

bool Finite(const Eigen::Vector3d& v) { return v.allFinite(); }

void CheckSequence(const pemcal::Sequence& s, const std::string& path) {
  const std::size_t n = s.t.size();
  if (s.source != path) Finding("source is '" + s.source + "', not the path");
  if (n == 0) Finding("an empty Sequence was returned instead of an Error");
  if (s.acc.size() != n || s.gyro.size() != n) Finding("sample vectors differ in length");
  if (!s.mag.empty() && s.mag.size() != n) Finding("magnetometer length differs");
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(s.t[k])) Finding("non-finite time at sample " + std::to_string(k));
    if (k > 0 && !(s.t[k] > s.t[k - 1])) Finding("time does not increase at " + std::to_string(k));
    if (!Finite(s.acc[k]) || !Finite(s.gyro[k]) || (!s.mag.empty() && !Finite(s.mag[k]))) {
      Finding("non-finite sample value at sample " + std::to_string(k));
    }
  }
  if (s.parts.empty()) Finding("no parts");
  int next = 0;
  for (const pemcal::SampleRange& p : s.parts) {
    if (p.begin != next || p.end <= p.begin) Finding("parts do not tile the samples");
    next = p.end;
  }
  if (next != s.size()) Finding("parts do not cover every sample");
  const double period = s.MedianPeriod();
  if (!std::isfinite(period) || period < 0.0) Finding("median period is not finite and >= 0");
}

void LoadOne(const std::string& path, const pemcal::LoadOptions& options) {
  try {
    CheckSequence(pemcal::LoadSequence(path, options), path);
  } catch (const pemcal::Error& e) {
    const std::string message = e.what();
    if (message.rfind(path + ":", 0) != 0) Finding("Error does not name the file: " + message);
  } catch (const std::exception& e) {
    Finding(std::string("unexpected exception ") + typeid(e).name() + ": " + e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static TempLog file;
  const std::string& path = file.Write(data, size);

  LoadOne(path, pemcal::LoadOptions{});

  pemcal::LoadOptions converted;
  converted.units.time_explicit = true;
  converted.units.time_to_s = 1e-3;
  converted.units.acc_to_mps2 = 9.80665;
  converted.units.acc_name = "g";
  converted.units.gyro_to_radps = M_PI / 180.0;
  converted.units.gyro_name = "deg/s";
  converted.gap_factor = 1.5;
  LoadOne(path, converted);
  return 0;
}
