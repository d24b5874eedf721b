// The one exception type of pemcal's input/output layer.
//
// Errors by layer: configuration and file input throw pemcal::Error with a
// message that names the file, line, column or key and what was expected;
// the numerical hot path returns bool ("cannot evaluate here"); library code
// never exits or aborts. The command line catches Error in main().
#ifndef PEMCAL_FRAMEWORK_ERROR_H_
#define PEMCAL_FRAMEWORK_ERROR_H_

#include <stdexcept>
#include <string>

namespace pemcal {

class Error : public std::runtime_error {
 public:
  /// exit_status: what the command line returns for it (README.md, "Exit
  /// status"): 2 for bad input, the default; a calibration that produced no
  /// usable estimate uses its own status.
  explicit Error(const std::string& message, int exit_status = 2)
      : std::runtime_error(message), exit_status_(exit_status) {}
  int exit_status() const { return exit_status_; }

 private:
  int exit_status_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_ERROR_H_
