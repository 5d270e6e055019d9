#pragma once
// What the machine file's tolerance says about an individual machine before anything is
// measured: the prior of calibration, and the draws that make synthetic as-built machines.
//
// Units: mm. Frame: each bore in its body's reference-pose frame (machine.hpp).

#include <array>
#include <cstdint>

#include "zbar/kinematics/machine.hpp"
#include "zbar/kinematics/tolerance_zone.hpp"

namespace zbar::calibration {

// The prior's standard deviation per axis of a bore centre at joint j is the zone's,
// zbar::zone_sigma_mm (kinematics/tolerance_zone.hpp); for the uniform zones the prior is the
// normal with the matching standard deviation.

// A machine whose bores are drawn from the tolerance zones around `nominal`'s current bores,
// every deviation multiplied by `scale` (scale 3: three times as bad as the drawing allows).
// The bore model draws each bore on its own; the joint model moves both bores of a joint
// together. Counter-based (Philox), so a seed gives the same machine on every platform.
// The result is marked as-built so that to_toml writes its [bores.<body>] sections.
// Throws std::invalid_argument when scale is negative or not finite.
Machine perturb_machine(const Machine& nominal, std::uint64_t seed, double scale);

}  // namespace zbar::calibration
