// gjmctl._native: one control period T of a single robot on velocity servos,
// compiled (optional: without it gjmctl.sim.loop runs the same period in
// Python, TwoRateConverter.rate_command and VelocityServoPlant.advance at each
// T1; see gjmctl.sim.servo_period).
//
// Inside a period [kT, (k+1)T) the torque law has spoken: τ(k) and H*(k)⁻¹
// are held. At each of the n = T/T1 servo instants k1 − 1 the two-rate
// conversion (40) turns them into the rate command
//
//     θ̇_d(k1) = θ̇(k1−1) − T1 H*⁻¹(k) {c*(k1−1) − τ(k)},
//
// with c* = c_j − M_jb M_bb⁻¹ c_b (3) at the state measured there (zero
// momentum, eq. (2)), and the servos hold it over T1 while the plant's RKMK4
// moves q. From Python each T1 costs a whole dynamics pass for c* and a call
// of the plant; here the n steps are one call, and the CRBA at each measured
// configuration serves the measured velocity, c* and the plant's first stage.

#pragma once

#include "model_arrays.hpp"
#include "step_control.hpp"

#include <memory>

namespace pybind11 {
class module_;
}

namespace gjmctl {

/// What ServoPeriod::advance returns: the state at (k+1)T and what the record keeps.
struct ServoPeriodResult {
  VectorXd q;           ///< configuration at (k+1)T
  VectorXd v;           ///< velocity at (k+1)T, zero momentum: [−M_bb⁻¹ M_bj θ̇; θ̇]
  VectorXd first_rate;  ///< θ̇_d of the period's first T1 [rad/s]
};

/// The n = T/T1 rate commands (40) and plant steps of one control period.
class ServoPeriod {
 public:
  /// Rebuild the model (free-flyer root, free-flyer and revolute joints): the
  /// controller's and the plant's, which are the same robot here. Each T1
  /// ``fast_period`` [s] is a hold interval of the servos with time constant
  /// ``time_constant`` [s] (0: ideal), in RKMK4 steps chosen by ``control``
  /// (step_control.hpp); a period is ``substeps`` T1.
  ServoPeriod(const ModelArrays& arrays, double time_constant, double fast_period, int substeps,
              const StepControl& control);
  ~ServoPeriod();
  ServoPeriod(const ServoPeriod&) = delete;
  ServoPeriod& operator=(const ServoPeriod&) = delete;

  /// From the state (q, v) measured at kT, whose c* is ``bias`` (the law's
  /// measurement), with τ(k) = ``torque`` [N·m] and H*(k)⁻¹ = ``inverse``
  /// held: the state at (k+1)T and the first rate command.
  ServoPeriodResult advance(const VectorRef& q, const VectorRef& v, const VectorRef& bias,
                            const VectorRef& torque,
                            const Eigen::Ref<const Eigen::MatrixXd>& inverse);

  /// The plant's RKMK4 steps so far: accepted and rejected.
  StepCount steps() const;

 private:
  struct Loop;  // the shared servo kinematics (servo_kinematics.hpp), in servo_period.cpp
  std::unique_ptr<Loop> loop_;
};

/// Adds ServoPeriod to gjmctl._native (servo_period_bindings.cpp).
void bind_servo_period(pybind11::module_& module);

}  // namespace gjmctl
