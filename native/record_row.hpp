// gjmctl._native: a record row as the compiled periods write it — one flat
// row of doubles per control step, each channel a column range of it
// (gjmctl.record.Recorder.table gives the rows; the channels are its views).

#pragma once

#include <Eigen/Core>

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace gjmctl {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// One record channel's place in a row: ``size`` values from ``offset``, of
/// shape ``shape`` (empty: a scalar), row by row.
struct Column {
  std::string name;
  Eigen::Index offset, size;
  std::vector<Eigen::Index> shape;
};

/// Channels as (name, shape) in row order.
using Shapes = std::vector<std::pair<std::string, std::vector<Eigen::Index>>>;

/// The channels every run records between its state and its model's measures
/// (gjmctl.record.CHANNELS, ``theta_dot`` to ``kinetic_energy``), for n joints.
inline Shapes task_channels(Eigen::Index n) {
  return {
      {"theta_dot", {n}},
      {"torque_command", {n}},
      {"torque_applied", {n}},
      {"rate_command", {n}},
      {"target_position", {3}},
      {"target_rotation", {3, 3}},
      {"target_linear_velocity", {3}},
      {"target_angular_velocity", {3}},
      {"frame_position", {3}},
      {"frame_rotation", {3, 3}},
      {"frame_twist", {6}},
      {"position_error", {3}},
      {"orientation_error", {3}},
      {"lyapunov", {}},
      {"damping_margin", {}},
      {"momentum_linear", {3}},
      {"momentum_angular", {3}},
      {"center_of_mass", {3}},
      {"kinetic_energy", {}},
  };
}

/// ``first``, then ``then``.
inline Shapes joined(Shapes first, const Shapes& then) {
  first.insert(first.end(), then.begin(), then.end());
  return first;
}

/// The columns of channels given as (name, shape) in row order.
inline std::vector<Column> columns_of(const Shapes& shapes) {
  std::vector<Column> columns;
  Eigen::Index offset = 0;
  for (const auto& [name, shape] : shapes) {
    Eigen::Index size = 1;
    for (Eigen::Index extent : shape) size *= extent;
    columns.push_back({name, offset, size, shape});
    offset += size;
  }
  return columns;
}

/// Where channel ``name`` starts in a row of ``columns``; throws std::logic_error if absent.
inline Eigen::Index offset_of(const std::vector<Column>& columns, const std::string& name) {
  for (const Column& column : columns) {
    if (column.name == name) return column.offset;
  }
  throw std::logic_error("no record channel " + name);
}

/// Values in a row of ``columns``.
inline Eigen::Index width_of(const std::vector<Column>& columns) {
  return columns.empty() ? 0 : columns.back().offset + columns.back().size;
}

/// Writes a row's channels one after the other (each matrix row by row, C order).
class RowWriter {
 public:
  explicit RowWriter(double* start) : at_(start) {}
  void scalar(double value) { *at_++ = value; }
  template <class Matrix>
  void matrix(const Matrix& value) {
    Eigen::Map<RowMajorMatrix>(at_, value.rows(), value.cols()) = value;
    at_ += value.size();
  }
  void fill(Eigen::Index size, double value) {
    Eigen::Map<Eigen::VectorXd>(at_, size).setConstant(value);
    at_ += size;
  }

 private:
  double* at_;
};

}  // namespace gjmctl
