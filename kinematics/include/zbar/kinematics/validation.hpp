#pragma once
// Physical validation of a machine, shared by Model::create and the file reader (which
// adds the line of the offending field).

#include <optional>
#include <stdexcept>
#include <string>

#include "zbar/kinematics/machine.hpp"

namespace zbar {

// Bounds far outside any wheel loader (the largest reach about 10 m and weigh 260 t), so
// that a finite but absurd value (a coordinate of 1e300) is refused when the machine is read
// instead of overflowing to inf in a cylinder length or a force.
inline constexpr double kMaxMachineLengthMm = 1e5;  // every coordinate and size: 100 m
inline constexpr double kMaxMachineMassKg = 1e6;    // every body and the full-scale payload
inline constexpr double kMaxInertiaKgm2 = 1e9;
inline constexpr double kMaxReliefMPa = 1000.0;
inline constexpr double kMaxToleranceRadiusMm = 100.0;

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
