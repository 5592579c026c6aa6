// The cooperative control period of coop_period.hpp: the loop's step, in its order
// (gjmctl.sim.loop._stepper with gjmctl.sim.system.CoopRobotsSystem).

#include "coop_period.hpp"

#include "model_arrays.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace gjmctl {

namespace {

/// The row's channels for robots of sizes (nq_h, nv_h), a tree of nq, nv and Σ n_h joints.
std::vector<Column> coop_columns(const std::vector<std::pair<int, int>>& robots, Eigen::Index nq,
                                 Eigen::Index nv, bool observes) {
  Eigen::Index robot_q = 0, robot_v = 0;
  for (const auto& [size_q, size_v] : robots) {
    robot_q += size_q;
    robot_v += size_v;
  }
  const Eigen::Index m = static_cast<Eigen::Index>(robots.size());
  const Shapes state = {
      {"time", {}}, {"q", {robot_q}}, {"v", {robot_v}}, {"tree_q", {nq}}, {"tree_v", {nv}},
  };
  Shapes measures = {
      {"gjm_determinant", {m}},
      {"gjm_min_singular", {m}},
      {"base_position", {m, 3}},
      {"base_rotation", {m, 3, 3}},
      {"object_position", {3}},
      {"object_rotation", {3, 3}},
      {"object_twist", {6}},
      {"robot_lyapunov", {m}},
      {"robot_damping_margin", {m}},
      {"robot_broken", {m}},
  };
  if (observes) {
    measures.push_back({"estimated_wrench", {m, 6}});
    measures.push_back({"share_wrench", {m, 6}});
  }
  return columns_of(joined(joined(state, task_channels(nv - 6)), measures));
}

/// The largest value that is not NaN, NaN if all are (gjmctl.record.peak).
double peak(const VectorXd& values) {
  double out = std::numeric_limits<double>::quiet_NaN();
  for (double value : values) {
    if (!std::isnan(value) && (std::isnan(out) || value > out)) out = value;
  }
  return out;
}

}  // namespace

MatrixXd CoopPlant::last_estimates(const VectorXd&, const VectorXd&) { return {}; }

CoopHeldTorque::CoopHeldTorque(std::shared_ptr<HeldTorqueRK4> loop, double duration,
                               const StepControl& control)
    : loop_(std::move(loop)), duration_(duration), control_(control) {
  if (!loop_) throw std::invalid_argument("the held-torque plant needs its RK4 loop");
  if (!(duration > 0.0) || !(control.max_step > 0.0) ||
      (control.adaptive && !(control.tolerance > 0.0))) {
    throw std::invalid_argument("the period, max_step and tolerance must be > 0");
  }
  count_.proposal = control.max_step;
}

CoopPeriodResult CoopHeldTorque::advance(const VectorXd& q, const VectorXd& v,
                                        const std::vector<VectorXd>&, const VectorXd& stacked) {
  auto [q_next, v_next] = loop_->interval(q, v, stacked, duration_, control_, count_);
  return {std::move(q_next), std::move(v_next), VectorXd(), MatrixXd()};
}

CoopServoTwoRate::CoopServoTwoRate(std::shared_ptr<CoopServoPeriod> period,
                                   std::vector<ObserverState> observers, const Vector6d& wrench)
    : period_(std::move(period)), observers_(std::move(observers)), wrench_(wrench) {
  if (!period_) throw std::invalid_argument("the servo plant needs its compiled period");
}

CoopPeriodResult CoopServoTwoRate::advance(const VectorXd& q, const VectorXd& v,
                                          const std::vector<VectorXd>& torques,
                                          const VectorXd&) {
  auto [q_next, v_next, first, estimates] = period_->run(q, v, torques, observers_, wrench_);
  return {std::move(q_next), std::move(v_next), std::move(first), std::move(estimates)};
}

MatrixXd CoopServoTwoRate::last_estimates(const VectorXd& q, const VectorXd& v) {
  return period_->observe(q, v, observers_);
}

CoopPeriod::CoopPeriod(std::shared_ptr<PeriodDynamics> tree, std::shared_ptr<RobotViews> views,
                       std::vector<CoopRobot> robots, const Eigen::Matrix4d& poi,
                       const MatrixXd& shares, std::shared_ptr<CoopPlant> plant, double period,
                       double diverged_rate)
    : tree_(std::move(tree)),
      views_(std::move(views)),
      robots_(std::move(robots)),
      poi_rotation_(poi.topLeftCorner<3, 3>()),
      poi_position_(poi.topRightCorner<3, 1>()),
      shares_(shares),
      plant_(std::move(plant)),
      period_(period),
      diverged_rate_(diverged_rate) {
  if (!tree_ || !views_ || !plant_) {
    throw std::invalid_argument("the cooperative period needs the tree's pass, views and plant");
  }
  const std::vector<std::pair<int, int>> sizes = views_->sizes();
  const Eigen::Index m = static_cast<Eigen::Index>(robots_.size());
  if (m == 0 || static_cast<Eigen::Index>(sizes.size()) != m) {
    throw std::invalid_argument("need one view per robot, and at least one robot");
  }
  check_size("shares rows", shares_.rows(), m);
  check_size("shares columns", shares_.cols(), 6);
  Eigen::Index joints = 0;  // Σ n_h, the tree's joints
  for (const CoopRobot& robot : robots_) {
    if (!robot.model) throw std::invalid_argument("a robot without its share model");
    check_size("v_indices", static_cast<Eigen::Index>(robot.v_indices.size()),
               robot.model->joints());
    for (int index : robot.v_indices) {
      if (index < 6 || index >= tree_->nv()) throw std::invalid_argument("v index out of range");
    }
    joints += robot.model->joints();
  }
  check_size("joints", joints, tree_->nv() - 6);
  q_ = VectorXd::Zero(tree_->nq());
  v_ = VectorXd::Zero(tree_->nv());
  columns_ = coop_columns(sizes, tree_->nq(), tree_->nv(), plant_->observes());
  applied_offset_ = offset_of(columns_, "torque_applied");
  rate_offset_ = offset_of(columns_, "rate_command");
  observer_offset_ = plant_->observes() ? offset_of(columns_, "estimated_wrench") : 0;
}

void CoopPeriod::set_state(const VectorRef& q, const VectorRef& v) {
  check_size("q", q.size(), q_.size());
  check_size("v", v.size(), v_.size());
  q_ = q;
  v_ = v;
  has_last_ = false;
}

MatrixXd CoopPeriod::share_wrench(double time, const MatrixXd& momenta,
                                     const Eigen::Vector3d& centre) {
  const Eigen::Index m = momenta.rows();
  MatrixXd wrench = MatrixXd::Constant(m, 6, std::numeric_limits<double>::quiet_NaN());
  if (has_last_) {
    // w_h: the change of robot h's momentum over the period, moved to the object's CoM
    // (at the mean of its two end positions); the robots' part of the object's balance,
    // F_ext − Σ_j w_j, shared by A_h.
    wrench = (momenta - last_momenta_) / (time - last_time_);
    const Eigen::Vector3d lever = 0.5 * (centre + last_centre_);
    for (Eigen::Index h = 0; h < m; ++h) {
      const Eigen::Vector3d force = wrench.row(h).head<3>().transpose();
      wrench.row(h).tail<3>() -= lever.cross(force).transpose();
    }
    const Vector6d total = plant_->object_wrench() - wrench.colwise().sum().transpose();
    for (Eigen::Index h = 0; h < m; ++h) {
      wrench.row(h) += shares_.row(h).cwiseProduct(total.transpose());
    }
  }
  has_last_ = true;
  last_time_ = time;
  last_momenta_ = momenta;
  last_centre_ = centre;
  return wrench;
}

StepStatus CoopPeriod::step(double time, const TaskTarget& target,
                            const std::vector<bool>& broken, bool advance,
                            Eigen::Ref<VectorXd> row) {
  check_size("row", row.size(), width());
  const std::size_t count = robots_.size();
  if (broken.size() != count) throw std::invalid_argument("need one broken flag per robot");
  const Eigen::Index m = static_cast<Eigen::Index>(count);
  const double none = std::numeric_limits<double>::quiet_NaN();

  // The tree's state and every robot's own q, v and momentum.
  const PeriodQuantities tree = tree_->quantities(q_, v_);
  const auto [qs, vs, momenta] = views_->at(q_, v_);

  // Robot h's measurement (A4): the object's pose and twist and its own joints; its law.
  const ObjectMotion object = object_motion(q_, v_);
  const Eigen::Vector3d position = q_.head<3>();
  const Eigen::Matrix3d poi_rotation = object.rotation * poi_rotation_;
  const Eigen::Vector3d poi_position = object.rotation * poi_position_ + position;
  const Eigen::Index n = v_.size() - 6;  // Σ n_h
  std::vector<VectorXd> torques(count);
  VectorXd theta_dot_c(n), command(n), stacked(n);
  VectorXd determinants(m), singular(m), lyapunovs(m), margins(m), flags(m);
  double lyapunov = 0.0;
  Eigen::Index offset = 0;
  for (std::size_t h = 0; h < count; ++h) {
    CoopRobot& robot = robots_[h];
    const auto [theta, theta_dot] = robot_joints(robot.v_indices, q_, v_);
    const Eigen::Index joints = theta.size();
    const DistributedQuantities d = robot.model->distributed(object.rotation, position, theta);
    const LawOutput out =
        robot.law.command(d.gjm, theta_dot, poi_rotation, poi_position, d.reduced_inertia, target);
    const Eigen::Index k = static_cast<Eigen::Index>(h);
    torques[h] = broken[h] ? VectorXd(VectorXd::Zero(joints)) : out.torque;
    margins[k] = broken[h] ? none : robot.law.margin(d.reduced_inertia, d.gjm, period_);
    determinants[k] = d.determinant;
    singular[k] = d.smallest_singular;
    lyapunovs[k] = out.lyapunov;
    flags[k] = broken[h] ? 1.0 : 0.0;
    if (!broken[h]) lyapunov += out.lyapunov;
    theta_dot_c.segment(offset, joints) = theta_dot;
    command.segment(offset, joints) = torques[h];
    for (Eigen::Index i = 0; i < joints; ++i) stacked[robot.v_indices[i] - 6] = torques[h][i];
    offset += joints;
  }
  const PoseErrors error = pose_errors(tree.frame_rotation, tree.frame_position, target.rotation,
                                       target.position);

  RowWriter write(row.data());
  write.scalar(time);
  for (const VectorXd& q : qs) write.matrix(q);
  for (const VectorXd& v : vs) write.matrix(v);
  write.matrix(q_);
  write.matrix(v_);
  write_task_channels(write, theta_dot_c, command, target, tree, error, lyapunov, peak(margins));
  write.matrix(determinants);
  write.matrix(singular);
  for (const VectorXd& q : qs) write.matrix(q.head<3>());
  for (const VectorXd& q : qs) write.matrix(attitude(q));
  write.matrix(position);
  write.matrix(object.rotation);
  write.matrix(object.twist);
  write.matrix(lyapunovs);
  write.matrix(margins);
  write.matrix(flags);
  if (plant_->observes()) {
    write.fill(6 * m, none);  // f̂ʰ: after the plant's update at kT
    write.matrix(share_wrench(time, momenta, position));
  }
  double* const observer = row.data() + observer_offset_;

  if (!advance) {
    if (plant_->observes()) {
      Eigen::Map<RowMajorMatrix>(observer, m, 6) = plant_->last_estimates(q_, v_);
    }
    return StepStatus::running;
  }
  CoopPeriodResult moved = plant_->advance(q_, v_, torques, stacked);
  if (plant_->holds_torque()) {  // held over [kT, (k+1)T)
    Eigen::Map<VectorXd>(row.data() + applied_offset_, n) = command;
  } else {  // the servos received rate commands, the first recorded
    Eigen::Map<VectorXd>(row.data() + rate_offset_, n) = moved.first_rate;
  }
  if (plant_->observes()) Eigen::Map<RowMajorMatrix>(observer, m, 6) = moved.estimates;
  q_ = std::move(moved.q);
  v_ = std::move(moved.v);
  return status_of(q_, v_, diverged_rate_);
}

}  // namespace gjmctl
