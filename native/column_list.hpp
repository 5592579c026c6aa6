// The pybind11 side of record_row.hpp (binding translation units only): a row's columns as
// the (name, offset, shape) tuples that gjmctl.record.Recorder.table takes.

#pragma once

#include "record_row.hpp"

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <vector>

namespace gjmctl {

/// [(name, offset, shape)] of ``columns``, shape a tuple (empty for a scalar).
inline pybind11::list column_list(const std::vector<Column>& columns) {
  pybind11::list out;
  for (const Column& column : columns) {
    out.append(pybind11::make_tuple(column.name, column.offset,
                                    pybind11::tuple(pybind11::cast(column.shape))));
  }
  return out;
}

}  // namespace gjmctl
