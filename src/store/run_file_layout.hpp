// src/store/run_file_layout.hpp — the datasets of a run file's tables, as the writer creates
// them and the checker expects them (internal; the user-facing description is docs/HDF5.md).
#pragma once

#include <string>
#include <vector>

#include "h5.hpp"
#include "ilgm/store/run_file.hpp"

namespace ilgm::engine::layout {

/// One dataset of a table: rows of `row_shape` elements (empty = scalar rows).
struct ColumnDef {
  std::string name;
  std::string units;
  std::string description;
  hid_t file_type = H5I_INVALID_HID;  ///< type in the file (borrowed or owned_type)
  hid_t mem_type = H5I_INVALID_HID;   ///< type in memory
  h5::Handle owned_type;              ///< enum types are created per column
  bool floating = false;
  std::vector<hsize_t> row_shape;
  std::string codes;  ///< enum columns: "0=success, 1=..." written as attribute `codes`
};

/// `/attempts`: attempt, condition, h_unit, v_unit, r_unit, outcome, E, reward, n_contacts,
/// grasp_type.
std::vector<ColumnDef> attempt_columns();
/// "-1=none, 0=power, 1=precision, 2=side, 3=other": the grasp-type codes (attribute
/// `grasp_type_codes` of `/postures`, `codes` of `/attempts/grasp_type`).
std::string grasp_type_codes();
/// `/weights/W_XY`: float64 rows of [post, pre].
ColumnDef weight_column(const std::string& name, const std::string& post, const std::string& pre,
                        hsize_t post_units, hsize_t pre_units);
/// `/weights/attempt`.
ColumnDef weight_attempt_column();
/// Names of the five connection matrices.
const std::vector<std::string>& weight_names();

}  // namespace ilgm::engine::layout
