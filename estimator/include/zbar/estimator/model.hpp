#pragma once
// A trained (or parameter-free) payload estimator as a file: the method, the machine design
// it was made for, the pipeline's filter settings, the feature list with its scaling and the
// network's layers. The format is "zbar.estimator-model/1" (estimator/README.md); the
// fixed-point core of estimator/core/ is exported from the same document.
//
// Units: the features' own (kPa, mm, mm/s, m/s^2, kg), seconds, hertz.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "zbar/kinematics/machine.hpp"

namespace zbar::estimator {

inline constexpr std::string_view kModelFormat = "zbar.estimator-model/1";
// The reference study's row interval (its appendix E), and the virtual loader's.
inline constexpr double kDefaultSamplePeriod_s = 0.015;
// The shortest row interval a model takes (1 MHz): velocities stay finite.
inline constexpr double kMinSamplePeriod_s = 1e-6;

// Dynamic and DynamicNet (the dynamic inverse, alone and with a residual network) are not
// in the fixed-point core: zbar export-estimator refuses them.
enum class Method : std::uint8_t { Static, ThesisEq1, Ann3, HybridVelocity, HybridAccel, Default, Dynamic, DynamicNet };
inline constexpr int kMethodCount = 8;
std::string_view name(Method m);
std::optional<Method> method_from_name(std::string_view s);
// "static, thesis-eq1, ann3, hybrid-velocity, hybrid-accel, default, dynamic, dynamic-net" for messages.
std::string method_list();
// Methods without a network: their model has no layers and one feature, the output itself.
bool has_network(Method m);

// The feature vocabulary of estimator/README.md, all after the pipeline's filtering.
enum class Feature : std::uint8_t {
  BoomHeadKPa,
  BoomRodKPa,
  BoomDiffKPa,  // head - rod
  BucketHeadKPa,
  BucketRodKPa,
  BoomCylMm,
  BucketCylMm,
  BoomVelMmps,
  BucketVelMmps,
  AccelX,
  AccelY,
  StaticKg,
  Eq1Kg,
  DynamicKg,  // the dynamic inverse (estimator/README.md step 5b); not in the fixed-point core
  // The direction of the last significant boom motion: +1 after the filtered boom velocity
  // last rose above +kLastMotionMmps, -1 after it last fell below -kLastMotionMmps, 0 before
  // either (a latch: it holds while the boom is still). Seal friction at rest keeps the sign
  // of the last motion; no other input says which. Not in the fixed-point core.
  BoomLastDir,
  // The accelerometer's activity, m/s^2: a first-order low-pass at kActivityCutoffHz of
  // |ax - ax_f| + |ay - ay_f|, the raw readings less the pipeline's filtered ones (the road's
  // shaking while travelling; near 0 parked). 0 without an accelerometer. Not in the core.
  AccelActivity,
};
inline constexpr int kFeatureCount = 16;
inline constexpr double kActivityCutoffHz = 0.25;
// The latch threshold of Feature::BoomLastDir on the filtered boom velocity, mm/s.
inline constexpr double kLastMotionMmps = 5.0;
constexpr int index(Feature f) { return static_cast<int>(f); }
std::string_view name(Feature f);
std::optional<Feature> feature_from_name(std::string_view s);
// True for the features that need the log's accelerometer columns.
bool needs_accelerometer(Feature f);

enum class Activation : std::uint8_t { Tanh, Linear };
std::string_view name(Activation a);

// y = activation(weights * x + biases); weights has one row per output.
struct Layer {
  Eigen::MatrixXd weights;
  Eigen::VectorXd biases;
  Activation activation = Activation::Tanh;
};

// Linear map of [min, max] onto [-1, 1], saturating outside it (a network is never asked
// to extrapolate beyond what it was trained on). A range with min == max (a feature that
// was constant in training) maps everything to 0.
struct Range {
  double min = -1.0;
  double max = 1.0;
  double to_unit(double x) const {
    if (!(max > min)) return 0.0;
    const double u = -1.0 + 2.0 * (x - min) / (max - min);
    return u < -1.0 ? -1.0 : u > 1.0 ? 1.0 : u;
  }
  double from_unit(double u) const {
    const double c = u < -1.0 ? -1.0 : u > 1.0 ? 1.0 : u;
    return min + 0.5 * (c + 1.0) * (max - min);
  }
};

struct EstimatorModel {
  Method method = Method::Static;
  std::string machine_name;   // informative: the machine the model was made with
  std::string geometry_hash;  // geometry_hash() of that machine's design; 16 hex digits
  double sample_period_s = kDefaultSamplePeriod_s;
  double input_cutoff_hz = 0.0;     // first-order low-pass on the inputs; 0 = none
  double velocity_cutoff_hz = 0.0;  // first-order low-pass on the differentiated lengths; 0 = none
  // Number of identical first-order stages of the input low-pass (1..4); each stage has
  // input_cutoff_hz. 1 is the fixed-point core's; the file's field is optional, default 1.
  int input_filter_order = 1;
  bool residual = false;            // output = static_kg + network when true
  // A residual model's gate at rest (0: none): output = base + g * network, g = v^2 / (v^2 +
  // v0^2) on the filtered boom velocity v (mm/s), v0 = rest_gate_mmps; the network is trained
  // with the gate. At rest the output is the base (the dynamic inverse) alone. Optional in
  // the file ("rest_gate_mmps"), written only when not 0. Not in the fixed-point core.
  double rest_gate_mmps = 0.0;
  // With a gate, also open it on a shaking machine (0: not): g = s^2 / (1 + s^2) with
  // s^2 = (v / v0)^2 + (accel_activity / a0)^2, a0 = rest_gate_accel_mps2. Optional in the
  // file, written only when not 0; needs the accelerometer.
  double rest_gate_accel_mps2 = 0.0;
  // A weighing window on the bucket (0: none): while the filtered bucket cylinder velocity
  // (pipeline step 3) exceeds hold_bucket_mmps in magnitude, and for hold_after_s after it
  // falls below, the output is the last estimate from before (the row's status says
  // "held"). Optional in the file, written only when not 0.
  // hold_release_kg > 0: a row inside a window whose own estimate differs from the held one
  // by more than this releases the window (that row and the rest of the window give their
  // own estimates): a change of load (a dump) is followed, not held. 0: never released.
  // hold_persist_kg > 0 and hold_persist_s > 0: a release by persistence beside it, for a
  // change of load smaller than hold_release_kg (a partial dump, a top-up): a window whose
  // rows' own estimates stay more than hold_persist_kg on one side of the held one for
  // hold_persist_s running (hold_persist_rows rows) is released on the last of them. The
  // estimate's own excursions while the bucket moves are short or change side, so they do
  // not release it. Either 0: no such release. Optional in the file, written with the window.
  double hold_bucket_mmps = 0.0;
  double hold_after_s = 0.0;
  double hold_release_kg = 0.0;
  double hold_persist_kg = 0.0;
  double hold_persist_s = 0.0;
  // In the fixed-point core too (estimator/firmware/README.md): the bucket velocity compared
  // in mm/s Q12, the timer in rows (hold_window_rows), the releases in integer kg and the
  // persistence in rows (hold_persist_rows).
  std::vector<Feature> features;
  std::vector<Range> input_scaling;  // one per feature
  Range output_scaling;              // the network's output (the residual for a residual model)
  std::vector<Layer> layers;         // empty for static and thesis-eq1
  nlohmann::ordered_json training = nlohmann::ordered_json::object();  // free-form record of the training

  // Sizes chain (features -> layers -> 1 output), finite numbers, a period of at least
  // kMinSamplePeriod_s, non-negative cutoffs below Nyquist, scaling ranges with a finite
  // span, hash of 16 hex digits. `why` names the field.
  bool IsValid(std::string* why) const;
  int parameter_count() const;
};

// Each method's input low-pass cutoff, Hz (0: none), when neither the command nor a model
// sets one. The study's methods see the logged signals as they are (its data were already
// through a 3 Hz filter, like the virtual loader's); static and default low-pass at 0.25 Hz:
// the boom bounces on its oil at 1 to 3 Hz, and a step in load is still followed to 0.9 % of
// the step 3 s later (exp(-2 pi 0.25 3)). One definition for zbar estimate, zbar train and
// zbar export-estimator, so the double and the fixed-point estimators filter alike.
double default_input_cutoff_hz(Method m);
// Each method's number of input low-pass stages: 1, except dynamic, dynamic-net and default
// (dynamic-net's design): 3 stages
// at 0.45 Hz follow a load step to 0.9 % of the step within 3 s like one stage at 0.25 Hz,
// attenuate the 1-3 Hz bounce three to ten times more, and leave the lengths smooth enough
// to differentiate twice (the linkage's accelerations of the dynamic inverse).
int default_input_filter_order(Method m);
// Does the method's single feature or network use the dynamic inverse?
bool is_dynamic(Method m);
// What a residual model's network is added to: its first feature, dynamic_kg (dynamic-net,
// and default since it took dynamic-net's design) or static_kg (a default trained with
// --features static_kg,...: the design before, which the core runs in fewer cycles).
Feature residual_base(const EstimatorModel& model);

// The parameter-free models: static (features [static_kg]), thesis-eq1 ([eq1_kg]) and
// dynamic ([dynamic_kg], input_filter_order from default_input_filter_order).
EstimatorModel make_parameter_free_model(Method m, const Machine& machine, double input_cutoff_hz,
                                         double sample_period_s = kDefaultSamplePeriod_s);

// A model file that cannot be used. what() reads "FILE: JSON pointer '/p': message", or
// "FILE: message" when the file as a whole is at fault (cannot be opened, is not JSON).
class ModelFileError : public std::runtime_error {
 public:
  ModelFileError(std::string source, std::string pointer, const std::string& message);
  const std::string& source() const { return source_; }
  const std::string& pointer() const { return pointer_; }

 private:
  std::string source_;
  std::string pointer_;
};

EstimatorModel parse_model_json(std::string_view text, const std::string& source);
EstimatorModel read_model_json(const std::filesystem::path& path);
// The weighing window's length in rows: a row whose bucket has been quiet for k rows (0: it
// moves on this row) is inside the window while k < hold_window_rows, i.e. k * dt <
// hold_after_s (at least 1: the moving row itself). The double pipeline and the fixed-point
// core count the same rows.
int hold_window_rows(const EstimatorModel& model);
// The release by persistence that zbar train gives a default model's window and zbar estimate
// a window it opens on a model without one: hold_persist_kg = this fraction of the machine's
// full scale, for hold_persist_s (README, "What limits `default` on truck-loading, and a
// weighing window": measured over the held-out runs and window_follow.py's changes).
inline constexpr double kDefaultHoldPersistFraction = 0.04;
inline constexpr double kDefaultHoldPersist_s = 1.25;
// The release by persistence's length in rows: ceil(hold_persist_s / dt), at least 1; 0 when
// it is off (hold_persist_kg or hold_persist_s 0). The double pipeline and the core count alike.
int hold_persist_rows(const EstimatorModel& model);

nlohmann::ordered_json to_json(const EstimatorModel& model);
// to_json as text (finite numbers only, two-space indent, trailing newline).
std::string to_json_text(const EstimatorModel& model);

// 64-bit FNV-1a of the machine's design, as 16 lower-case hex digits: nominal joints, full
// scale, body masses and centres of gravity, payload centre of gravity and both cylinders'
// specifications. Not the name, the as-built [bores], the [sensors] offsets, inertias or the
// tolerance: a model trained on the drawing serves every calibrated machine of that design,
// calibration changing only the machine file, while a model of another design is refused.
std::string geometry_hash(const Machine& machine);

// Throws ModelFileError (pointer "/machine/geometry_hash") when the model was made for
// another design than `machine`'s.
void require_same_design(const EstimatorModel& model, const Machine& machine, const std::string& model_source);

}  // namespace zbar::estimator
