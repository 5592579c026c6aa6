// gjmctl._native, the package's one compiled module: pybind11 bindings of
// plant_rk4.hpp (the torque plants' RK4 loop), period_dynamics.hpp (the
// per-period dynamics quantities), task_law.hpp (law (18)/(38)) and
// control_period.hpp (a whole control period); servo_period_bindings.cpp binds
// servo_period.hpp (a velocity-servo period). Python wrappers: gjmctl.native.

#include "column_list.hpp"
#include "contact_rk4.hpp"
#include "control_period.hpp"
#include "coop.hpp"
#include "coop_period.hpp"
#include "decompositions.hpp"
#include "period_dynamics.hpp"
#include "plant_rk4.hpp"
#include "servo_period.hpp"
#include "task_law.hpp"

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace py = pybind11;

namespace {

/// The quantities of ``pass`` at one state, computed by ``fill`` into one new buffer, as
/// read-only NumPy views of it (one per slot of the layout, in its order).
template <class Fill>
py::list views(const gjmctl::PeriodDynamics& pass, Fill fill) {
  py::array_t<double> buffer(pass.size());
  fill(Eigen::Map<Eigen::VectorXd>(buffer.mutable_data(), pass.size()));
  py::detail::array_proxy(buffer.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  constexpr py::ssize_t item = sizeof(double);
  py::list out;
  for (const gjmctl::Slot& slot : pass.layout()) {
    const double* start = buffer.data() + slot.offset;
    if (slot.vector) {  // the views inherit the buffer's flags: read-only
      out.append(py::array_t<double>({slot.rows}, {item}, start, buffer));
    } else {
      out.append(py::array_t<double>({slot.rows, slot.cols}, {slot.cols * item, item}, start,
                                     buffer));
    }
  }
  return out;
}

gjmctl::ModelArrays arrays(std::vector<std::string> kinds, std::vector<int> parents,
                           std::vector<Eigen::Vector3d> axes,
                           std::vector<Eigen::Matrix4d> placements, std::vector<double> masses,
                           std::vector<Eigen::Vector3d> levers,
                           std::vector<Eigen::Matrix3d> inertias, Eigen::VectorXd armature,
                           Eigen::Matrix<double, 6, 1> gravity) {
  return {std::move(kinds),  std::move(parents),  std::move(axes),
          std::move(placements), std::move(masses), std::move(levers),
          std::move(inertias), std::move(armature), gravity};
}

/// The TaskLaw of the keyword arguments gjmctl.control.transpose.TransposeLaw.kernel gives.
gjmctl::TaskLaw task_law(std::vector<int> linear_rows, std::vector<int> angular_rows,
                         std::vector<int> linear_axes, std::vector<int> angular_axes,
                         double position_stiffness, double orientation_stiffness,
                         Eigen::MatrixXd linear_damping, Eigen::MatrixXd angular_damping,
                         double position_limit, double orientation_limit, double alpha_linear,
                         double alpha_angular, double gamma_linear, double gamma_angular,
                         double max_linear_speed, double max_angular_speed,
                         Eigen::MatrixXd joint_damping) {
  return gjmctl::TaskLaw(
      {std::move(linear_rows), std::move(angular_rows), std::move(linear_axes),
       std::move(angular_axes)},
      {position_stiffness, orientation_stiffness, std::move(linear_damping),
       std::move(angular_damping), position_limit, orientation_limit, alpha_linear,
       alpha_angular, gamma_linear, gamma_angular, max_linear_speed, max_angular_speed,
       std::move(joint_damping)});
}

gjmctl::TaskTarget task_target(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& position,
                               const Eigen::Vector3d& linear_velocity,
                               const Eigen::Vector3d& angular_velocity) {
  return {rotation, position, linear_velocity, angular_velocity};
}

py::tuple law_output(const gjmctl::LawOutput& out) {
  return py::make_tuple(out.torque, out.position_error, out.axes_error, out.orientation_error,
                        out.lyapunov);
}

void bind_control_period(py::module_& module) {
  using gjmctl::ControlPeriod;
  using gjmctl::TaskController;
  using gjmctl::TaskLaw;
  py::class_<TaskLaw>(module, "TaskLaw")
      .def(py::init(&task_law), py::arg("linear_rows"), py::arg("angular_rows"),
           py::arg("linear_axes"), py::arg("angular_axes"), py::arg("position_stiffness"),
           py::arg("orientation_stiffness"), py::arg("linear_damping"),
           py::arg("angular_damping"), py::arg("position_limit"), py::arg("orientation_limit"),
           py::arg("alpha_linear"), py::arg("alpha_angular"), py::arg("gamma_linear"),
           py::arg("gamma_angular"), py::arg("max_linear_speed"), py::arg("max_angular_speed"),
           py::arg("joint_damping"),
           "Law (18)/(38) on a task space (gjmctl.control.transpose.TransposeLaw.kernel).")
      .def(
          "command",
          [](const TaskLaw& self, const Eigen::MatrixXd& gjm, const Eigen::VectorXd& theta_dot,
             const Eigen::Matrix3d& frame_rotation, const Eigen::Vector3d& frame_position,
             const Eigen::MatrixXd& reduced_inertia, const Eigen::Matrix3d& target_rotation,
             const Eigen::Vector3d& target_position, const Eigen::Vector3d& linear_velocity,
             const Eigen::Vector3d& angular_velocity) {
            const gjmctl::LawOutput out = self.command(
                gjm, theta_dot, frame_rotation, frame_position, reduced_inertia,
                task_target(target_rotation, target_position, linear_velocity, angular_velocity));
            return law_output(out);
          },
          py::arg("gjm"), py::arg("theta_dot"), py::arg("frame_rotation"),
          py::arg("frame_position"), py::arg("reduced_inertia"), py::arg("target_rotation"),
          py::arg("target_position"), py::arg("target_linear_velocity"),
          py::arg("target_angular_velocity"), "(τ_d, e_L, E_A, e_A, W) at one instant.")
      .def("margin", &TaskLaw::margin, py::arg("reduced_inertia"), py::arg("gjm"),
           py::arg("period"), "μ with the nominal damping (and D).");
  py::class_<TaskController>(module, "TaskController")
      .def(py::init<const gjmctl::ModelArrays&, int, const Eigen::Matrix4d&, std::vector<int>,
                    TaskLaw>(),
           py::arg("model"), py::arg("frame_joint"), py::arg("frame_placement"),
           py::arg("rows"), py::arg("law"),
           "Law (18)/(38) of one robot from its measured (q, v) (gjmctl.control.CompiledLaw).")
      .def(
          "command",
          [](TaskController& self, const gjmctl::VectorRef& q, const gjmctl::VectorRef& v,
             const Eigen::Matrix3d& target_rotation, const Eigen::Vector3d& target_position,
             const Eigen::Vector3d& linear_velocity, const Eigen::Vector3d& angular_velocity) {
            return law_output(self.checked(
                q, v,
                task_target(target_rotation, target_position, linear_velocity, angular_velocity)));
          },
          py::arg("q"), py::arg("v"), py::arg("target_rotation"), py::arg("target_position"),
          py::arg("target_linear_velocity"), py::arg("target_angular_velocity"),
          "(τ_d, e_L, E_A, e_A, W) at the measured (q, v), after the public state's checks.")
      .def(
          "torque",
          [](TaskController& self, const gjmctl::VectorRef& q, const gjmctl::VectorRef& v,
             const Eigen::Matrix3d& target_rotation, const Eigen::Vector3d& target_position,
             const Eigen::Vector3d& linear_velocity, const Eigen::Vector3d& angular_velocity) {
            return self
                .checked(q, v,
                         task_target(target_rotation, target_position, linear_velocity,
                                     angular_velocity))
                .torque;
          },
          py::arg("q"), py::arg("v"), py::arg("target_rotation"), py::arg("target_position"),
          py::arg("target_linear_velocity"), py::arg("target_angular_velocity"),
          "τ_d at the measured (q, v), after the public state's checks [N·m].");
  py::class_<gjmctl::PeriodPlant, std::shared_ptr<gjmctl::PeriodPlant>>(
      module, "PeriodPlant", "A plant as ControlPeriod drives it, one period at a time.");
  py::class_<gjmctl::HeldTorquePeriod, gjmctl::PeriodPlant,
             std::shared_ptr<gjmctl::HeldTorquePeriod>>(module, "HeldTorquePeriod")
      .def(py::init<const gjmctl::ModelArrays&, double, const gjmctl::StepControl&>(),
           py::arg("model"), py::arg("duration"), py::arg("control"),
           "The held-torque plant's period of ``duration`` seconds, in RKMK4 steps chosen by "
           "``control``.");
  py::class_<gjmctl::ServoTwoRatePeriod, gjmctl::PeriodPlant,
             std::shared_ptr<gjmctl::ServoTwoRatePeriod>>(module, "ServoTwoRatePeriod")
      .def(py::init<const gjmctl::ModelArrays&, double, double, int,
                    const gjmctl::StepControl&>(),
           py::arg("model"), py::arg("time_constant"), py::arg("fast_period"),
           py::arg("substeps"), py::arg("control"),
           "Velocity servos under the two-rate conversion (40): a period of ``substeps`` "
           "T1 = ``fast_period`` [s], each in RKMK4 steps chosen by ``control`` (ServoPeriod).");
  py::class_<ControlPeriod>(module, "ControlPeriod")
      .def(py::init<const gjmctl::ModelArrays&, int, const Eigen::Matrix4d&, std::vector<int>,
                    TaskLaw, std::shared_ptr<gjmctl::PeriodPlant>, double, double>(),
           py::arg("model"), py::arg("frame_joint"), py::arg("frame_placement"),
           py::arg("rows"), py::arg("law"), py::arg("plant"), py::arg("period"),
           py::arg("diverged_rate"),
           "A run's control periods: the robot's model (gjmctl.native.model_arrays), its "
           "controlled frame and task rows, the law, the plant, T.")
      .def_property_readonly(
          "columns",
          [](const ControlPeriod& self) { return gjmctl::column_list(self.columns()); },
          "(name, offset, shape) of each record channel in a row.")
      .def_property_readonly("width", &ControlPeriod::width, "Values in a record row.")
      .def("set_state", &ControlPeriod::set_state, py::arg("q"), py::arg("v"),
           "Set the plant state (q, v) of the next step.")
      .def(
          "step",
          [](ControlPeriod& self, Eigen::Ref<Eigen::VectorXd> row, double time,
             const Eigen::Matrix3d& target_rotation, const Eigen::Vector3d& target_position,
             const Eigen::Vector3d& linear_velocity, const Eigen::Vector3d& angular_velocity,
             bool advance) {
            return static_cast<int>(self.step(
                time,
                task_target(target_rotation, target_position, linear_velocity, angular_velocity),
                advance, row));
          },
          py::arg("row"), py::arg("time"), py::arg("target_rotation"),
          py::arg("target_position"), py::arg("target_linear_velocity"),
          py::arg("target_angular_velocity"), py::arg("advance"),
          "Step k: the record row into ``row``, then (``advance``) the plant to (k+1)T; "
          "0 running, 1 non-finite state, 2 joint rates above the divergence rate.")
      .def_property_readonly(
          "plant_steps",
          [](const ControlPeriod& self) {
            const gjmctl::StepCount count = self.plant_steps();
            return py::make_tuple(count.accepted, count.rejected, count.gave_up);
          },
          "The plant's RKMK4 steps so far: (accepted, rejected, intervals given up).")
      .def_property_readonly("q", &ControlPeriod::q, "The plant configuration.")
      .def_property_readonly("v", &ControlPeriod::v, "The plant velocity.");
}

/// StepControl (step_control.hpp).
void bind_step_control(py::module_& module) {
  using gjmctl::StepControl;
  py::class_<StepControl>(module, "StepControl")
      .def(py::init([](double max_step, double tolerance, bool adaptive) {
             return StepControl{max_step, tolerance, adaptive};
           }),
           py::arg("max_step"), py::arg("tolerance"), py::arg("adaptive"),
           "How a plant's RKMK4 steps are chosen (gjmctl.integrator.StepControl).")
      .def_readonly("max_step", &StepControl::max_step)
      .def_readonly("tolerance", &StepControl::tolerance)
      .def_readonly("adaptive", &StepControl::adaptive);
}

}  // namespace

PYBIND11_MODULE(_native, module) {
  using gjmctl::HeldTorqueRK4;
  using gjmctl::PeriodDynamics;
  module.doc() = "gjmctl's compiled parts on Pinocchio's library (see gjmctl.native).";
  module.attr("PINOCCHIO_VERSION") = gjmctl::pinocchio_version();
  py::class_<gjmctl::ModelArrays>(module, "ModelArrays")
      .def(py::init(&arrays), py::arg("kinds"), py::arg("parents"), py::arg("axes"),
           py::arg("placements"), py::arg("masses"), py::arg("levers"), py::arg("inertias"),
           py::arg("armature"), py::arg("gravity"),
           "A Pinocchio model's joints 1.. as plain arrays, what every compiled class "
           "rebuilds its model from (gjmctl.native.model_arrays).");
  bind_step_control(module);
  gjmctl::bind_coop(module);
  py::class_<HeldTorqueRK4, std::shared_ptr<HeldTorqueRK4>>(module, "HeldTorqueRK4")
      .def(py::init<const gjmctl::ModelArrays&>(),
           py::arg("model"),
           "Rebuild a free-flyer-rooted model from its joints 1.. "
           "(the lists of gjmctl.native.model_arrays).")
      .def_property_readonly("nq", &HeldTorqueRK4::nq)
      .def_property_readonly("nv", &HeldTorqueRK4::nv)
      .def("acceleration", &HeldTorqueRK4::acceleration, py::arg("q"), py::arg("v"),
           py::arg("torque"), "v̇ = ABA(q, v, [0; torque]) [m/s², rad/s²].")
      .def("advance", &HeldTorqueRK4::advance, py::arg("q"), py::arg("v"), py::arg("torque"),
           py::arg("step"), py::arg("steps"),
           "``steps`` RK4 steps of ``step`` seconds with the joint torques held; returns (q, v).")
      .def(
          "interval",
          [](HeldTorqueRK4& self, const gjmctl::VectorRef& q, const gjmctl::VectorRef& v,
             const gjmctl::VectorRef& torque, double duration, double max_step, double tolerance,
             bool adaptive, double proposal) {
            gjmctl::StepCount count{proposal, 0, 0};
            auto [q1, v1] =
                self.interval(q, v, torque, duration, {max_step, tolerance, adaptive}, count);
            return py::make_tuple(q1, v1, count.proposal, count.accepted, count.rejected,
                                  count.gave_up);
          },
          py::arg("q"), py::arg("v"), py::arg("torque"), py::arg("duration"),
          py::arg("max_step"), py::arg("tolerance"), py::arg("adaptive"), py::arg("proposal"),
          "One hold interval of ``duration`` s by the step rule (gjmctl.integrator); returns "
          "(q, v, the next proposal [s], steps accepted, rejected, intervals given up).")
      .def(
          "interval_ends",
          [](HeldTorqueRK4& self, const gjmctl::VectorRef& q, const gjmctl::VectorRef& v,
             const gjmctl::VectorRef& torque, double duration, double max_step, double tolerance,
             bool adaptive, double proposal) {
            gjmctl::StepCount count{proposal, 0, 0};
            gjmctl::StepEnds ends;
            self.interval(q, v, torque, duration, {max_step, tolerance, adaptive}, count, &ends);
            return py::make_tuple(ends.times, ends.q, ends.v, count.proposal, count.accepted,
                                  count.rejected, count.gave_up);
          },
          py::arg("q"), py::arg("v"), py::arg("torque"), py::arg("duration"),
          py::arg("max_step"), py::arg("tolerance"), py::arg("adaptive"), py::arg("proposal"),
          "The same error-controlled interval, with each accepted step's end: (times [s], "
          "[q], [v], proposal, accepted, rejected, given up).");
  py::class_<gjmctl::ServoRK4>(module, "ServoRK4")
      .def(py::init<const gjmctl::ModelArrays&>(),
           py::arg("model"), "The velocity-servo plant's RK4 loop on a model_arrays model.")
      .def("velocity", &gjmctl::ServoRK4::velocity, py::arg("q"), py::arg("theta_dot"),
           "v = [−M_bb⁻¹ M_bj θ̇; θ̇] at q (zero momentum, eq. (2)).")
      .def("advance", &gjmctl::ServoRK4::advance, py::arg("q"), py::arg("theta_dot"),
           py::arg("command"), py::arg("time_constant"), py::arg("step"), py::arg("steps"),
           "``steps`` RKMK4 steps under the held rate command; returns (q, v) at the end.")
      .def(
          "interval",
          [](gjmctl::ServoRK4& self, const gjmctl::VectorRef& q,
             const gjmctl::VectorRef& theta_dot, const gjmctl::VectorRef& command,
             double time_constant, double duration, double max_step, double tolerance,
             bool adaptive, double proposal) {
            gjmctl::StepCount count{proposal, 0, 0};
            auto [q1, v1] = self.interval(q, theta_dot, command, time_constant, duration,
                                          {max_step, tolerance, adaptive}, count);
            return py::make_tuple(q1, v1, count.proposal, count.accepted, count.rejected,
                                  count.gave_up);
          },
          py::arg("q"), py::arg("theta_dot"), py::arg("command"), py::arg("time_constant"),
          py::arg("duration"), py::arg("max_step"), py::arg("tolerance"), py::arg("adaptive"),
          py::arg("proposal"),
          "One hold interval of ``duration`` s under the held rate command by the step rule; "
          "returns (q, v, the next proposal [s], steps accepted, rejected, intervals given up).");
  module.def("damping_margin", &gjmctl::damping_margin, py::arg("reduced_inertia"),
             py::arg("gjm"), py::arg("damping"), py::arg("period"),
             "μ = T λ_max(H*⁻¹ Jᵀ K J) (gjmctl.control.task.sampled_damping_margin).");
  py::class_<PeriodDynamics, std::shared_ptr<PeriodDynamics>>(module, "PeriodDynamics")
      .def(py::init<const gjmctl::ModelArrays&, int, const Eigen::Matrix4d&, std::vector<int>>(),
           py::arg("model"), py::arg("frame_joint"), py::arg("frame_placement"),
           py::arg("rows"),
           "The model of gjmctl.native.model_arrays, its controlled frame (parent joint, "
           "placement) and task rows.")
      .def_property_readonly(
          "layout",
          [](const PeriodDynamics& self) {
            py::list slots;
            for (const gjmctl::Slot& slot : self.layout()) {
              const py::tuple shape = slot.vector ? py::tuple(py::make_tuple(slot.rows))
                                                  : py::tuple(py::make_tuple(slot.rows, slot.cols));
              slots.append(py::make_tuple(slot.name, slot.offset, shape));
            }
            return slots;
          },
          "(name, offset, shape) of each quantity in the output buffer (C order).")
      .def(
          "at",
          [](PeriodDynamics& self, const gjmctl::VectorRef& q, const gjmctl::VectorRef& v) {
            return views(self, [&](Eigen::Ref<Eigen::VectorXd> out) { self.at(q, v, out); });
          },
          py::arg("q"), py::arg("v"),
          "The quantities at (q, v): read-only views of one buffer, in the layout's order.")
      .def(
          "at_zero_momentum",
          [](PeriodDynamics& self, const gjmctl::VectorRef& q,
             const gjmctl::VectorRef& theta_dot) {
            return views(self,
                         [&](Eigen::Ref<Eigen::VectorXd> out) { self.at_zero_momentum(q, theta_dot, out); });
          },
          py::arg("q"), py::arg("theta_dot"),
          "The same at q with joint rates θ̇ and zero momentum (eq. (2)).");
  bind_control_period(module);
  gjmctl::bind_servo_period(module);
  gjmctl::bind_contact(module);
  gjmctl::bind_coop_period(module);
}
