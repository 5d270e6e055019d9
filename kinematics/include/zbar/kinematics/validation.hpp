#pragma once
// Physical validation of a machine, shared by Model::create and the file reader (which
// adds the line of the offending field).

#include <optional>
#include <stdexcept>
#include <string>

#include "zbar/kinematics/machine.hpp"

namespace zbar {

struct MachineProblem {
  std::string field;    // dotted machine-file key, e.g. "bodies.boom.mass_kg"
  std::string message;  // includes the offending value
};

// The first physically impossible value, if any.
std::optional<MachineProblem> find_problem(const Machine& m);

class MachineInvalid : public std::invalid_argument {
 public:
  explicit MachineInvalid(MachineProblem p)
      : std::invalid_argument("field '" + p.field + "': " + p.message), problem_(std::move(p)) {}
  const MachineProblem& problem() const { return problem_; }

 private:
  MachineProblem problem_;
};

}  // namespace zbar
