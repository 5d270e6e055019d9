#pragma once
// Every physical parameter of the virtual loader, with its default and the reasoning or
// source behind it. Nothing here is tuned to make a result come out: each default is a
// value an engineer would pick for a 15-25 t wheel loader before seeing any log, and each
// can be overridden in a scenario file (table and key named beside each field). The ones that
// depend on the machine's size (geometry, flows, hoses, seals, tyres) are given for the
// reference machine (kReferenceSizing, below) and scaled from the machine file.
//
// Units: SI inside (m, kg, s, Pa, N); the scenario file uses the unit its key names
// (_mm, _MPa, _L, _kgm2, ...). Frame: the machine file's front-frame axes, x forward, y up.

#include <array>
#include <optional>

#include "zbar/kinematics/topology.hpp"

namespace zbar::simulation {

// [vehicle]: the half-car the linkage rides on. Lengths that depend on the machine's size
// default to multiples of the boom's pivot-to-hinge length |A-F| (the one size every
// machine file has), with the ratios of a John Deere 644J-class loader (the reference
// study's machine: |A-F| about 2.9 m, wheelbase 3.35 m, 23.5R25 tyres of 0.8 m radius).
struct VehicleParameters {
  // Operating weight / rated payload is about 2.6 for wheel loaders (644J: 17.9 t for
  // 6.75 t); the chassis is what remains after the linkage. vehicle.chassis_mass_kg
  std::optional<double> chassis_mass_kg;
  double operating_weight_per_payload = 2.6;  // vehicle.operating_weight_per_payload
  // Axles in machine axes (m). Defaults: the front axle one tyre radius (0.28 |AF|) ahead
  // of A and 0.55 |AF| below it: on a Z-bar loader the boom pivot sits on the loader tower
  // above the rear of the front tyre, so that the boom reaches forward over the tyre and the
  // bucket clears it (side views of 644/950-class loaders). Wheelbase 1.15 |AF|.
  // (Until 2026-12 the default put the axle 0.10 |AF| *behind* A, which lengthened the
  // payload's lever about the front tyres by 1.1 m and left the machine tipping at about its
  // rated payload.)
  std::optional<double> front_axle_x_m, front_axle_y_m, wheelbase_m;
  // Chassis (front and rear frame, engine, counterweight) CG in machine axes (m). x default:
  // where the counterweight must put it for the machine to meet its rating: ISO 14397-1
  // (SAE J818) rates a wheel loader's operating load at no more than 50 % of its full-turn
  // static tipping load, and straight ahead it tips at a higher load than in full turn, so
  // a machine rated at the limit tips straight ahead at about twice its rated payload. The
  // default solves the moment balance about the front tyres' contact, frame level, linkage
  // at the machine file's reference pose (boom level, hinge F at maximum reach, where the
  // load's lever is longest): chassis moment = linkage moment + ratio x full-scale payload
  // x payload lever. y default: 0.15 |AF| above the front axle.
  std::optional<double> chassis_cg_x_m, chassis_cg_y_m;
  double static_tipping_load_per_payload = 2.0;  // vehicle.static_tipping_load_per_payload
  // Tyres carry no pull: past the tipping load the rear axle lifts off and the frame rotates
  // about the front tyres. A frame pitched this far off level (on flat ground the tyres'
  // compliance pitches it by under a degree at the rated load) is a tip-over in progress:
  // the run stops there with status "tipped over" instead of integrating a somersault
  // (the model has no bucket-ground contact to stop it). vehicle.pitch_limit_deg
  double pitch_limit_rad = 10.0 * 3.14159265358979323846 / 180.0;
  // Chassis pitch inertia about its CG: a uniform box of wheelbase x 0.75 wheelbase.
  std::optional<double> chassis_pitch_inertia_kgm2;  // vehicle.chassis_pitch_inertia_kgm2
  // 23.5R25 L3 tyres: radial stiffness about 1.2 MN/m each (earthmover tyre data sheets
  // quote 1.0-1.5 MN/m at rated inflation), two per axle: 2.4 MN/m per axle on the
  // reference machine (kReferenceSizing); by default scaled with the machine's operating
  // weight over the reference's, since a loader's tyres are chosen for its axle loads (the
  // static deflection and the bounce frequency stay those of the reference).
  std::optional<double> tyre_vertical_stiffness_N_per_m;  // per axle; vehicle.tyre_stiffness_N_per_m
  // Tyre damping: about 5 % of critical for the bounce mode (rubber hysteresis; loaders
  // have no other suspension). Per axle: 2.0e4 Ns/m on the reference, scaled as the
  // stiffness (so the damping ratio stays).
  std::optional<double> tyre_vertical_damping_Ns_per_m;  // vehicle.tyre_damping_Ns_per_m
  std::optional<double> tyre_radius_m;  // 0.28 |AF|; vehicle.tyre_radius_m
  // Tread and carcass longitudinal compliance between the wheels (driven at the commanded
  // speed by the drivetrain) and the ground, all four tyres: about 0.5 MN/m per tyre on the
  // reference (2.0e6 N/m, damping 4.0e4 Ns/m, about 10 % of critical), scaled as the
  // vertical stiffness.
  std::optional<double> tyre_longitudinal_stiffness_N_per_m;  // vehicle.longitudinal_stiffness_N_per_m
  std::optional<double> tyre_longitudinal_damping_Ns_per_m;   // vehicle.longitudinal_damping_Ns_per_m
  double traction_coefficient = 0.6;  // gravel/earth; vehicle.traction_coefficient
  // The contact patch averages the road over its length (moving average = sinc filter).
  double contact_length_m = 0.35;  // vehicle.contact_length_m
  // Speed-profile limits of the operator/drivetrain.
  double acceleration_mps2 = 1.0;  // vehicle.acceleration_mps2
  double braking_mps2 = 2.0;       // vehicle.braking_mps2
  // Accelerometer on the front frame, machine axes (m); default midway between A and B.
  std::optional<double> accelerometer_x_m, accelerometer_y_m;
};

// [hydraulics]
struct HydraulicParameters {
  // ISO VG 46 mineral oil: density at 15 C, tangent bulk modulus of air-free oil about
  // 1.4-1.6 GPa at 40 C (hydraulics handbooks); undissolved air 0.5 % by volume at
  // atmospheric pressure compressed adiabatically (n = 1.4). The air gives the soft,
  // pressure-dependent stiffness at low pressure and keeps pressures positive.
  double oil_density_kg_per_m3 = 870.0;          // hydraulics.oil_density_kg_per_m3
  double oil_bulk_modulus_Pa = 1.5e9;            // hydraulics.oil_bulk_modulus_MPa
  double air_fraction_at_atmosphere = 0.005;     // hydraulics.air_fraction
  double air_polytropic_index = 1.4;             // hydraulics.air_polytropic_index
  double atmosphere_Pa = 101325.0;
  // Hose wall compliance: two-wire braid hoses expand about 2 % in volume at 14 MPa
  // (manufacturers' volumetric-expansion tables), i.e. about 0.7 GPa.
  double hose_bulk_modulus_Pa = 0.7e9;  // hydraulics.hose_bulk_modulus_MPa
  // Hose volumes per cylinder line (L): 1" (head) and 3/4" (rod) lines of 3-4.5 m on the
  // reference (boom 1.5 / 1.0, bucket 2.0 / 1.3); by default scaled with the function's
  // head-side swept volume over the reference's, as the lines are sized for its flow, so
  // that hose and chamber share the oil's compliance as on the reference.
  std::optional<double> boom_head_hose_L, boom_rod_hose_L;      // hydraulics.boom_head_hose_L, ...
  std::optional<double> bucket_head_hose_L, bucket_rod_hose_L;  // hydraulics.bucket_head_hose_L, ...
  // Oil left in a chamber at its end of stroke (ports, cushion spear): 20 mm of its area.
  double dead_length_m = 0.020;  // hydraulics.dead_length_mm
  // Load-sensing variable pump (closed-centre system): 130 cm^3/rev on the reference, margin
  // 2 MPa, the machine file's relief as pressure cut-off. Pump line volume 2 L. The
  // displacement defaults to the reference's scaled with the boom's head-side swept volume
  // (count x head area x stroke) over the reference's: a loader's pump is sized for its
  // cycle times, which are about the same across classes (a full raise in 5-6 s on
  // manufacturers' sheets from 5 t to 30 t), not for a fixed flow. (Until 2026-12 it was
  // 130 cm^3/rev for every machine: a 5-t machine file raised its boom three times as fast
  // in % of stroke, a 30-t one at half the speed and short of the scenarios' targets.)
  std::optional<double> pump_displacement_m3_per_rev;  // hydraulics.pump_displacement_cm3
  double load_sense_margin_Pa = 2.0e6;           // hydraulics.load_sense_margin_MPa
  double pump_regulation_band_Pa = 0.5e6;        // hydraulics.pump_regulation_band_MPa
  double pump_line_L = 2.0;                      // hydraulics.pump_line_L
  double tank_Pa = 0.2e6;  // return-line back pressure, gauge; hydraulics.tank_MPa
  // Spool: four metering edges, each opening to `spool_area_mm2` at full lever (sized for
  // 250 L/min at the load-sense margin), closed inside a 10 % overlap. 100 mm^2 on the
  // reference for both functions; by default each function's spool is scaled with its
  // head-side swept volume over the reference's (the pump's rule); given, both use it.
  std::optional<double> spool_area_m2;   // hydraulics.spool_area_mm2 (boom and bucket)
  double spool_overlap = 0.10;     // hydraulics.spool_overlap
  double discharge_coefficient = 0.7;  // sharp-edged orifice; hydraulics.discharge_coefficient
  // Below this pressure drop an orifice's flow turns laminar (linear), so the flow law is smooth.
  double laminar_transition_Pa = 0.1e6;  // hydraulics.laminar_transition_MPa
  // Port relief valves crack at port_relief_factor x the machine file's relief pressure and
  // pass 300 L/min at 2 MPa over cracking; anti-cavitation checks refill from tank.
  double port_relief_factor = 1.15;             // hydraulics.port_relief_factor
  double relief_gain_m3_per_s_Pa = 2.5e-9;      // hydraulics.relief_gain_Lmin_per_MPa
  double anticavitation_gain_m3_per_s_Pa = 2.5e-9;
  // Operator: the lever moves between commands in this time (smoothstep).
  double lever_ramp_s = 0.3;  // hydraulics.lever_ramp_s
  // With a target position the operator closes the lever linearly over this part of the stroke.
  double target_band_fraction = 0.05;  // hydraulics.target_band
  // End-of-stroke cushions: the last 25 mm throttle the outflow (damping growing to
  // cushion_damping_Ns_per_m at the stop), then the stop itself: a stiff spring-damper.
  double cushion_length_m = 0.025;                 // hydraulics.cushion_length_mm
  double cushion_damping_Ns_per_m = 2.0e6;         // hydraulics.cushion_damping_Ns_per_m
  double stop_stiffness_N_per_m = 2.0e9;           // steel on steel through the cylinder
  double stop_damping_Ns_per_m = 2.0e6;
};

// [friction]
struct FrictionParameters {
  // Seal friction per cylinder, F = sign_smooth(v) * (Fc + (Fs - Fc) exp(-(v/vs)^2)) + Fv * v.
  // Coulomb part: seal preload plus a fraction of the chamber pressure forces (industrial
  // cylinders lose 2-5 % of their force to friction at low speed; 1.5 % per side here).
  // The preload is 400 N per cylinder on the reference (kReferenceSizing); by default scaled
  // with the cylinder's bore over the reference function's, as a seal's preload and viscous
  // drag grow with its circumference (the pressure part scales by itself).
  std::optional<double> seal_coulomb_N;    // friction.seal_coulomb_N
  double seal_coulomb_per_force = 0.015;   // friction.seal_coulomb_per_force
  double seal_static_ratio = 1.5;          // breakaway / Coulomb; friction.seal_static_ratio
  double stribeck_velocity_mps = 0.005;    // friction.stribeck_velocity_mmps
  // sign(v) is smoothed as tanh(v / smoothing): well below any speed the scenarios command.
  double smoothing_velocity_mps = 0.001;   // friction.smoothing_velocity_mmps
  // Viscous part at 40 C, growing with the chamber pressures, scaled by the oil's
  // kinematic viscosity at the run's temperature (Walther's equation, ISO VG 46).
  // 3000 Ns/m and 150 Ns/m per MPa per cylinder on the reference, scaled as the preload.
  std::optional<double> seal_viscous_Ns_per_m;          // friction.seal_viscous_Ns_per_m
  std::optional<double> seal_viscous_per_MPa_Ns_per_m;  // friction.seal_viscous_per_MPa_Ns_per_m
  // ISO VG 46: 46 mm^2/s at 40 C (the grade's definition), 6.8 mm^2/s at 100 C (VI ~ 100).
  double viscosity_40C_mm2_per_s = 46.0;
  double viscosity_100C_mm2_per_s = 6.8;
  // Pin friction: greased steel pins in hardened bushings, mu 0.08-0.15 (machine-design
  // handbooks); torque = mu * pin radius * |pin force|.
  double pin_friction_coefficient = 0.12;  // friction.pin_coefficient
  // Pin radii (m), by joint; default: half the boom rod diameter for the linkage pins
  // (A, E, F, G, I; loader pins are of the order of the cylinder rods) and half the rod
  // diameter of the cylinder a pin carries for B, D (boom) and C, H (bucket).
  std::array<std::optional<double>, kJointCount> pin_radius_m{};  // friction.pin_radius_mm.A ...
};

// [sensors]: what a controller reads.
struct SensorParameters {
  // Pressure transducers 0-40 MPa (gauge): 0.25 % FS offset and 0.5 % gain error (1 sigma,
  // drawn per seed), 0.2 % FS white noise at the 1 kHz analogue rate (pump ripple,
  // electrical), 12-bit conversion.
  double pressure_full_scale_Pa = 40e6;
  double pressure_offset_sigma_Pa = 100e3;
  double pressure_gain_sigma = 0.005;
  double pressure_noise_sigma_Pa = 80e3;
  double pressure_adc_bits = 12;
  // Stroke sensors (percent of stroke): 0.2 % gain error, 0.05 % noise, 0.1 % quantisation;
  // their offset is the machine's [sensors] offset (the as-built file's when given).
  double stroke_gain_sigma = 0.002;
  double stroke_noise_sigma_pct = 0.05;
  double stroke_quantum_pct = 0.1;
  // Two-axis MEMS accelerometer +-2 g: 0.05 m/s^2 offset, 1 % gain, noise density
  // 200 ug/sqrt(Hz) over the 500 Hz analogue band (0.04 m/s^2), 12-bit.
  double accel_offset_sigma_mps2 = 0.05;
  double accel_gain_sigma = 0.01;
  double accel_noise_sigma_mps2 = 0.04;
  double accel_full_scale_mps2 = 2.0 * 9.80665;
  // The reference study: a 3 Hz low-pass (second-order Butterworth here) and a sample every 15 ms.
  double lowpass_hz = 3.0;
  double sample_period_s = 0.015;
  double analogue_rate_hz = 1000.0;  // the rate at which the analogue chain is evaluated
};

// [solver]: Boost.Odeint rosenbrock4 (L-stable, order 4 with an embedded order-3 error
// estimate): the hydraulic chambers, reliefs and end stops are stiff (time constants of
// 0.1-1 ms against a 60 s run), so an explicit method would be held to its stability limit.
struct SolverParameters {
  // On states in m, m/s, rad and MPa: 1e-5 is 0.01 mm and 10 Pa, a hundred times finer than
  // the sensors resolve (1 mm of stroke, 10 kPa). The transport run's acceleration RMS and
  // pressure extremes agree to 0.5 % between 1e-4, 1e-5 and 1e-6.
  double absolute_tolerance = 1e-5;
  double relative_tolerance = 1e-5;
};

// The machine that the flow, hose and tyre defaults above are given for: the reference
// study's 644J-class loader as examples/machines/zbar-15t.toml draws it. Other machines scale
// them by their own swept volumes and operating weight (Plant's constructor), so that the
// reference itself gets exactly the values above.
struct ReferenceSizing {
  int boom_count = 2;
  double boom_bore_mm = 140.0, boom_stroke_mm = 1010.0;
  int bucket_count = 1;
  double bucket_bore_mm = 180.0, bucket_stroke_mm = 780.0;
  double full_scale_payload_kg = 6750.0;
  double operating_weight_per_payload = 2.6;  // VehicleParameters' default: 17.55 t
  double pump_displacement_m3_per_rev = 130e-6;
  double spool_area_m2 = 100e-6;
  double boom_head_hose_L = 1.5, boom_rod_hose_L = 1.0;
  double bucket_head_hose_L = 2.0, bucket_rod_hose_L = 1.3;
  double tyre_vertical_stiffness_N_per_m = 2.4e6, tyre_vertical_damping_Ns_per_m = 2.0e4;
  double tyre_longitudinal_stiffness_N_per_m = 2.0e6, tyre_longitudinal_damping_Ns_per_m = 4.0e4;
  double seal_coulomb_N = 400.0, seal_viscous_Ns_per_m = 3000.0, seal_viscous_per_MPa_Ns_per_m = 150.0;
};
inline constexpr ReferenceSizing kReferenceSizing{};

struct PlantParameters {
  VehicleParameters vehicle;
  HydraulicParameters hydraulics;
  FrictionParameters friction;
  SensorParameters sensors;
  SolverParameters solver;
  // Rotational inertia of the payload about its CG: a heap of section 1.2 m x 0.8 m,
  // (1.2^2 + 0.8^2) / 12 = 0.17 m^2 per kg. [payload] inertia_m2_per_kg
  double payload_inertia_m2_per_kg = 0.17;
};

}  // namespace zbar::simulation
