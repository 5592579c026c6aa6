// pybind11 bindings of coop.hpp and coop_period.hpp (Python wrappers: gjmctl.coop.share_pass,
// gjmctl.coop.servo_period, gjmctl.coop.robot_views, gjmctl.sim.coop_period).

#include "column_list.hpp"
#include "coop.hpp"
#include "coop_period.hpp"

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace py = pybind11;

namespace gjmctl {

namespace {

/// An ObserverState from (f̂ʰ, None) or (f̂ʰ, (Hʰ, cʰ, ζʰ)).
ObserverState observer_state(const py::handle& item) {
  const py::tuple pair = item.cast<py::tuple>();
  ObserverState state;
  state.estimate = pair[0].cast<Vector6d>();
  if (!pair[1].is_none()) {
    const py::tuple last = pair[1].cast<py::tuple>();
    state.has_last = true;
    state.last = {last[0].cast<MatrixXd>(), last[1].cast<VectorXd>(), last[2].cast<VectorXd>()};
  }
  return state;
}

}  // namespace

void bind_coop(py::module_& module) {
  py::class_<ShareModel, std::shared_ptr<ShareModel>>(module, "ShareModel")
      .def(py::init<const ModelArrays&, const Vector6d&, double, const Eigen::Matrix3d&,
                    const Eigen::Vector3d&, std::vector<int>>(),
           py::arg("branch"), py::arg("share"), py::arg("object_mass"),
           py::arg("object_inertia"), py::arg("poi"), py::arg("rows"),
           "Robot h's branch (gjmctl.native.model_arrays), the diagonal of its "
           "share A_h, the object's mass and inertia, the point of interest and task rows.")
      .def_property_readonly("joints", &ShareModel::joints)
      .def(
          "distributed",
          [](ShareModel& self, const Matrix3Ref& rotation, const Vector3Ref& position,
             const VectorRef& theta) {
            DistributedQuantities d = self.distributed(rotation, position, theta);
            return py::make_tuple(d.gjm, d.full, d.h_tilde, d.h_hm, d.determinant,
                                  d.smallest_singular, d.reduced_inertia);
          },
          py::arg("rotation"), py::arg("position"), py::arg("theta"),
          "(Jʰ, Jʰ all rows, H̃_hs, H_hm, det Jʰ, σ_min Jʰ, H*ʰ) at the object pose and θʰ "
          "(eqs. (43)(45)(46)).")
      .def(
          "share_model",
          [](ShareModel& self, const Matrix3Ref& rotation, const Vector3Ref& position,
             const VectorRef& twist, const VectorRef& theta, const VectorRef& theta_dot) {
            ShareQuantities s = self.share_model(rotation, position, twist, theta, theta_dot);
            return py::make_tuple(s.inertia, s.bias, s.velocity);
          },
          py::arg("rotation"), py::arg("position"), py::arg("twist"), py::arg("theta"),
          py::arg("theta_dot"), "(Hʰ, cʰ, ζʰ) of robot h plus its share (eq. (47)).");
  py::class_<CoopServoRK4>(module, "CoopServoRK4")
      .def(py::init<const ModelArrays&>(), py::arg("tree"),
           "The cooperative tree (gjmctl.native.model_arrays).")
      .def("momentum", &CoopServoRK4::momentum, py::arg("q"), py::arg("v"),
           "[P; L] at (q, v): world axes, L about the inertial origin [kg·m/s, kg·m²/s].")
      .def("velocity", &CoopServoRK4::velocity, py::arg("q"), py::arg("rates"),
           py::arg("momentum"), "The tree's v with these joint rates and momentum [P; L].")
      .def("advance", &CoopServoRK4::advance, py::arg("q"), py::arg("v"), py::arg("rates"),
           py::arg("wrench"), py::arg("step"), py::arg("steps"),
           "``steps`` RKMK4 steps with the joint rates held and a constant object wrench; "
           "returns (q, v).")
      .def(
          "interval",
          [](CoopServoRK4& self, const VectorRef& q, const VectorRef& v, const VectorRef& rates,
             const Vector6d& wrench, double duration, double max_step, double tolerance,
             bool adaptive, double proposal) {
            StepCount count{proposal, 0, 0};
            const StepControl control{max_step, tolerance, adaptive};
            auto [q1, v1] = self.interval(q, v, rates, wrench, duration, control, count);
            return py::make_tuple(q1, v1, count.proposal, count.accepted, count.rejected,
                                  count.gave_up);
          },
          py::arg("q"), py::arg("v"), py::arg("rates"), py::arg("wrench"), py::arg("duration"),
          py::arg("max_step"), py::arg("tolerance"), py::arg("adaptive"), py::arg("proposal"),
          "One hold interval of ``duration`` s by the step rule; returns (q, v, the next "
          "proposal [s], steps accepted, rejected, intervals given up).");
  py::class_<CoopServoPeriod, std::shared_ptr<CoopServoPeriod>>(module, "CoopServoPeriod")
      .def(py::init([](const ModelArrays& tree, const std::vector<ModelArrays>& branches,
                       std::vector<Vector6d> shares, std::vector<std::vector<int>> v_indices,
                       std::vector<Eigen::Matrix<double, 6, 6>> nominal_inertias,
                       double object_mass, const Eigen::Matrix3d& object_inertia,
                       const Eigen::Vector3d& poi, std::vector<int> rows, double decay,
                       double fast_period, int substeps, const StepControl& control) {
             return new CoopServoPeriod(tree, branches, shares, v_indices, nominal_inertias,
                                        object_mass, object_inertia, poi, std::move(rows), decay,
                                        fast_period, substeps, control);
           }),
           py::arg("tree"), py::arg("branches"), py::arg("shares"), py::arg("v_indices"),
           py::arg("nominal_inertias"), py::arg("object_mass"), py::arg("object_inertia"),
           py::arg("poi"), py::arg("rows"), py::arg("decay"), py::arg("fast_period"),
           py::arg("substeps"), py::arg("control"),
           "The plant's tree, each robot's branch, share diagonal, tree v indices and H̄_0ʰ; "
           "the object, poi, task rows; the observer's decay, T1, T/T1 and the step rule.")
      .def_property_readonly(
          "plant_steps",
          [](const CoopServoPeriod& self) {
            const StepCount count = self.steps();
            return py::make_tuple(count.accepted, count.rejected, count.gave_up);
          },
          "The plant's RKMK4 steps so far: (accepted, rejected, intervals given up).")
      .def(
          "run",
          [](CoopServoPeriod& self, const VectorRef& q, const VectorRef& v,
             const std::vector<VectorXd>& torques, py::list observers, const Vector6d& wrench) {
            std::vector<ObserverState> states;
            for (const py::handle& item : observers) states.push_back(observer_state(item));
            auto [q1, v1, first, estimates] = self.run(q, v, torques, states, wrench);
            py::list out;
            for (const ObserverState& state : states) {
              out.append(py::make_tuple(
                  state.estimate,
                  py::make_tuple(state.last.inertia, state.last.bias, state.last.velocity)));
            }
            return py::make_tuple(q1, v1, first, estimates, out);
          },
          py::arg("q"), py::arg("v"), py::arg("torques"), py::arg("observers"),
          py::arg("wrench"),
          "One period from (q, v) with the held torques and the observers "
          "[(f̂ʰ, None | (Hʰ, cʰ, ζʰ))]; returns (q, v, first rates, estimates at kT, "
          "observers after the period).");
  py::class_<RobotViews, std::shared_ptr<RobotViews>>(module, "RobotViews")
      .def(py::init([](const ModelArrays& tree, const std::vector<ModelArrays>& robots,
                       std::vector<int> base_joints, std::vector<Eigen::Matrix4d> base_placements,
                       std::vector<std::vector<int>> v_indices) {
             return new RobotViews(tree, robots, base_joints, base_placements, v_indices);
           }),
           py::arg("tree"), py::arg("robots"), py::arg("base_joints"),
           py::arg("base_placements"), py::arg("v_indices"),
           "The tree; each robot's own model, the tree joint of its base body, its model "
           "root's placement in that joint's frame and the tree v indices of its rates.")
      .def("at", &RobotViews::at, py::arg("q"), py::arg("v"),
           "([q_h], [v_h], momenta (m × 6) [P; L] about the origin) at the tree's (q, v).");
}

void bind_coop_period(py::module_& module) {
  py::class_<CoopPlant, std::shared_ptr<CoopPlant>>(
      module, "CoopPlant", "A cooperative plant as CoopPeriod drives it, one period at a time.");
  py::class_<CoopHeldTorque, CoopPlant, std::shared_ptr<CoopHeldTorque>>(module, "CoopHeldTorque")
      .def(py::init<std::shared_ptr<HeldTorqueRK4>, double, const StepControl&>(),
           py::arg("loop"), py::arg("duration"), py::arg("control"),
           "The tree's held-torque plant: its compiled RK4 loop, each period of ``duration`` "
           "s in steps chosen by ``control``.");
  py::class_<CoopServoTwoRate, CoopPlant, std::shared_ptr<CoopServoTwoRate>>(module,
                                                                            "CoopServoTwoRate")
      .def(py::init([](std::shared_ptr<CoopServoPeriod> period, py::list observers,
                       const Vector6d& wrench) {
             std::vector<ObserverState> states;
             for (const py::handle& item : observers) states.push_back(observer_state(item));
             return std::make_shared<CoopServoTwoRate>(std::move(period), std::move(states),
                                                       wrench);
           }),
           py::arg("period"), py::arg("observers"), py::arg("wrench"),
           "The tree on velocity servos: the compiled CoopServoPeriod, the observers at the "
           "start [(f̂ʰ, None | (Hʰ, cʰ, ζʰ))] and the object wrench [F; τ].");
  py::class_<CoopPeriod>(module, "CoopPeriod")
      .def(py::init([](std::shared_ptr<PeriodDynamics> tree, std::shared_ptr<RobotViews> views,
                       const std::vector<std::shared_ptr<ShareModel>>& models,
                       const std::vector<TaskLaw>& laws,
                       const std::vector<std::vector<int>>& v_indices,
                       const Eigen::Matrix4d& poi, const MatrixXd& shares,
                       std::shared_ptr<CoopPlant> plant, double period, double diverged_rate) {
             if (laws.size() != models.size() || v_indices.size() != models.size()) {
               throw std::invalid_argument("need one share model, law and index list a robot");
             }
             std::vector<CoopRobot> robots;
             for (std::size_t h = 0; h < models.size(); ++h) {
               robots.push_back({models[h], laws[h], v_indices[h]});
             }
             return new CoopPeriod(std::move(tree), std::move(views), std::move(robots), poi,
                                   shares, std::move(plant), period, diverged_rate);
           }),
           py::arg("tree"), py::arg("views"), py::arg("models"), py::arg("laws"),
           py::arg("v_indices"), py::arg("poi"), py::arg("shares"), py::arg("plant"),
           py::arg("period"), py::arg("diverged_rate"),
           "The tree's PeriodDynamics (frame: the point of interest), the RobotViews, per robot "
           "its ShareModel, TaskLaw and tree v indices; the poi in the object frame (4 × 4), "
           "the shares' diagonals (m × 6), the plant, T [s] and the divergence rate [rad/s].")
      .def_property_readonly(
          "columns",
          [](const CoopPeriod& self) { return column_list(self.columns()); },
          "(name, offset, shape) of each channel in a record row.")
      .def_property_readonly("width", &CoopPeriod::width, "Values in a record row.")
      .def("set_state", &CoopPeriod::set_state, py::arg("q"), py::arg("v"),
           "Set the tree's state (q, v) of the next step.")
      .def(
          "step",
          [](CoopPeriod& self, Eigen::Ref<VectorXd> row, double time,
             const Eigen::Matrix3d& target_rotation, const Eigen::Vector3d& target_position,
             const Eigen::Vector3d& linear_velocity, const Eigen::Vector3d& angular_velocity,
             const std::vector<bool>& broken, bool advance) {
            const TaskTarget target{target_rotation, target_position, linear_velocity,
                                    angular_velocity};
            return static_cast<int>(self.step(time, target, broken, advance, row));
          },
          py::arg("row"), py::arg("time"), py::arg("target_rotation"),
          py::arg("target_position"), py::arg("target_linear_velocity"),
          py::arg("target_angular_velocity"), py::arg("broken"), py::arg("advance"),
          "Step k: write the record row, move the plant to (k+1)T with ``advance``; returns "
          "0 running, 1 a non-finite state, 2 joint rates above the divergence rate.")
      .def_property_readonly(
          "plant_steps",
          [](const CoopPeriod& self) {
            const StepCount count = self.plant_steps();
            return py::make_tuple(count.accepted, count.rejected, count.gave_up);
          },
          "The plant's RKMK4 steps so far: (accepted, rejected, intervals given up).")
      .def_property_readonly("q", &CoopPeriod::q, "The tree's configuration.")
      .def_property_readonly("v", &CoopPeriod::v, "The tree's velocity.");
}

}  // namespace gjmctl
