#include "run_file_layout.hpp"

#include "ilgm/sim/types.hpp"

namespace ilgm::engine::layout {

namespace {

ColumnDef fixed(std::string name, hid_t file_type, hid_t mem_type, bool floating, std::string units,
                std::string description) {
  ColumnDef def;
  def.name = std::move(name);
  def.file_type = file_type;
  def.mem_type = mem_type;
  def.floating = floating;
  def.units = std::move(units);
  def.description = std::move(description);
  return def;
}

ColumnDef i64(std::string name, std::string units, std::string description) {
  return fixed(std::move(name), H5T_STD_I64LE, H5T_NATIVE_INT64, false, std::move(units),
               std::move(description));
}
ColumnDef i32(std::string name, std::string units, std::string description) {
  return fixed(std::move(name), H5T_STD_I32LE, H5T_NATIVE_INT32, false, std::move(units),
               std::move(description));
}
ColumnDef f64(std::string name, std::string units, std::string description) {
  return fixed(std::move(name), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, true, std::move(units),
               std::move(description));
}

/// An int8 enum column; members (name, code).
ColumnDef enum_column(std::string name, const std::vector<std::pair<std::string, int>>& members,
                      std::string description) {
  ColumnDef def;
  def.name = std::move(name);
  def.owned_type = h5::enum_type(members, "enum type of " + def.name);
  def.file_type = def.owned_type;
  def.mem_type = def.owned_type;
  def.floating = false;
  def.units = "code";
  def.description = std::move(description);
  for (const auto& [member, value] : members) {
    def.codes += (def.codes.empty() ? "" : ", ") + std::to_string(value) + "=" + member;
  }
  return def;
}

std::vector<std::pair<std::string, int>> outcome_members() {
  std::vector<std::pair<std::string, int>> members;
  for (int i = 0; i < sim::kNumOutcomes; ++i) {
    members.emplace_back(sim::outcome_name(static_cast<sim::Outcome>(i)), i);
  }
  return members;
}

std::vector<std::pair<std::string, int>> grasp_members() {
  std::vector<std::pair<std::string, int>> members;
  for (int i = -1; i < sim::kNumGraspTypes; ++i) {
    members.emplace_back(sim::grasp_type_name(static_cast<sim::GraspType>(i)), i);
  }
  return members;
}

}  // namespace

std::vector<ColumnDef> attempt_columns() {
  std::vector<ColumnDef> c;
  c.push_back(i64("attempt", "index", "0-based attempt index in the learning session"));
  c.push_back(i32("condition", "index", "A unit of the input condition (MODEL.md 5.1)"));
  c.push_back(i32("h_unit", "index", "chosen H (hand position) unit; -1 if none was chosen"));
  c.push_back(i32("v_unit", "index", "chosen V (virtual finger) unit; -1 if none was chosen"));
  c.push_back(i32("r_unit", "index",
                  "chosen R (wrist rotation) unit; -1 if none was chosen (no R in SE1a)"));
  c.push_back(enum_column("outcome", outcome_members(), "how the attempt ended (MODEL.md 4)"));
  c.push_back(f64("E", "1", "stability cost E (MODEL.md 4.9); NaN when it was not computed"));
  c.push_back(f64("reward", "1", "reward rs of the attempt (MODEL.md 4.10)"));
  c.push_back(i32("n_contacts", "count", "contacts in the contact list, palm included"));
  c.push_back(enum_column("grasp_type", grasp_members(),
                          "grasp type of a successful grasp (MODEL.md 6); none otherwise"));
  return c;
}

std::string grasp_type_codes() { return enum_column("grasp_type", grasp_members(), "").codes; }

ColumnDef weight_column(const std::string& name, const std::string& post, const std::string& pre,
                        hsize_t post_units, hsize_t pre_units) {
  ColumnDef def = f64(name, "1",
                      "connection weights " + pre + "->" + post + " [snapshot, " + post +
                          " unit, " + pre + " unit] (MODEL.md 5.4)");
  def.row_shape = {post_units, pre_units};
  return def;
}

ColumnDef weight_attempt_column() {
  return i64("attempt", "index", "attempts of learning done when each snapshot was taken");
}

const std::vector<std::string>& weight_names() {
  static const std::vector<std::string> names{"W_AH", "W_AV", "W_AR", "W_HR", "W_VR"};
  return names;
}

}  // namespace ilgm::engine::layout
