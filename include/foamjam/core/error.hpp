#pragma once
// Errors. Two kinds, both carrying a complete, user-readable message:
//  * InputError: something the user gave (scene, flag, file) is not allowed.
//    It names the field, the value and what is allowed. Apps exit with 2.
//  * RunError: the simulation itself failed (non-finite state, escaped
//    bubble, runaway energy). Apps exit with 3; output written so far stays.
// Kernels never throw; checks run at step boundaries.
#include <stdexcept>
#include <string>

namespace foamjam {

class InputError : public std::runtime_error {
 public:
  InputError(const std::string& field, const std::string& value, const std::string& allowed)
      : std::runtime_error(field + ": got " + value + "; " + allowed),
        field_(field) {}
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The run was stopped by SIGINT or SIGTERM (not a failure of the job).
class Interrupted : public RunError {
 public:
  using RunError::RunError;
};

}  // namespace foamjam
