#include "ilgm/learn/layers.hpp"

#include <algorithm>
#include <cmath>

#include "ilgm/core/error.hpp"

namespace ilgm::learn {


std::vector<double> evenly_spaced(std::int64_t n, double first, double last, double single) {
  ILGM_DEMAND(n >= 1, "a layer dimension needs at least one unit");
  if (n == 1) return {single};
  std::vector<double> values(static_cast<std::size_t>(n));
  const double span = last - first;
  for (std::int64_t i = 0; i < n; ++i) {
    values[static_cast<std::size_t>(i)] =
        first + span * static_cast<double>(i) / static_cast<double>(n - 1);
  }
  values.back() = last;  // exact end point whatever the rounding
  return values;
}

GridLayer::GridLayer(const std::vector<std::vector<double>>& axes) {
  ILGM_DEMAND(!axes.empty() && axes.size() <= 3, "a layer has 1 to 3 dimensions");
  for (int d = 0; d < 3; ++d) {
    if (d < static_cast<int>(axes.size())) {
      ILGM_DEMAND(!axes[d].empty(), "every layer dimension needs at least one unit");
      axes_[d] = axes[d];
    } else {
      axes_[d] = {0.0};
    }
    n_[d] = static_cast<int>(axes_[d].size());
  }
  const std::int64_t size = std::int64_t{n_[0]} * n_[1] * n_[2];
  ILGM_DEMAND(size <= (1 << 26), "layer too large");
  size_ = static_cast<int>(size);
}

int GridLayer::grid_distance2(int unit_a, int unit_b) const {
  const auto a = coords(unit_a), b = coords(unit_b);
  int d2 = 0;
  for (int d = 0; d < 3; ++d) d2 += (a[d] - b[d]) * (a[d] - b[d]);
  return d2;
}

double GridLayer::grid_position(int d, double value) const {
  const auto& axis = axes_[d];
  if (axis.size() < 2) return 0.0;
  const double step = (axis.back() - axis.front()) / static_cast<double>(axis.size() - 1);
  if (step == 0.0) return 0.0;
  return (value - axis.front()) / step;
}

namespace {

sim::Condition default_placement(const Config& c) {
  sim::Condition p;
  p.tilt_rad = deg_to_rad(c.object_tilt_deg);
  p.azimuth_rad = deg_to_rad(c.object_azimuth_deg);
  p.elevation_rad = deg_to_rad(c.object_elevation_deg);
  p.distance_mu = c.object_distance;
  return p;
}

double centre(double a, double b) { return 0.5 * (a + b); }

}  // namespace

ConditionSet build_conditions(const Config& c) {
  ConditionSet set;
  const sim::Condition base = default_placement(c);
  if (c.condition == "none") {
    set.kind = ConditionKind::kNone;
    set.grid = GridLayer(std::vector<std::vector<double>>{{0.0}});
    set.placements = {base};
  } else if (c.condition == "tilt") {
    set.kind = ConditionKind::kTilt;
    const double lo = deg_to_rad(c.minTILT), hi = deg_to_rad(c.maxTILT);
    set.grid = GridLayer({evenly_spaced(c.tilt_code_len, lo, hi, centre(lo, hi))});
    for (int u = 0; u < set.grid.size(); ++u) {
      sim::Condition p = base;
      p.tilt_rad = set.grid.preferred(u, 0);
      set.placements.push_back(p);
    }
  } else if (c.condition == "location") {
    set.kind = ConditionKind::kLocation;
    const double az0 = deg_to_rad(c.obj_locMER_range_deg[0]);
    const double az1 = deg_to_rad(c.obj_locMER_range_deg[1]);
    const double el0 = deg_to_rad(c.obj_locPAR_range_deg[0]);
    const double el1 = deg_to_rad(c.obj_locPAR_range_deg[1]);
    const double r0 = c.obj_locRAD_range[0], r1 = c.obj_locRAD_range[1];
    set.grid = GridLayer({evenly_spaced(c.obj_locMER_code_len, az0, az1, centre(az0, az1)),
                          evenly_spaced(c.obj_locPAR_code_len, el0, el1, centre(el0, el1)),
                          evenly_spaced(c.obj_locRAD_code_len, r0, r1, centre(r0, r1))});
    for (int u = 0; u < set.grid.size(); ++u) {
      sim::Condition p = base;
      p.azimuth_rad = set.grid.preferred(u, 0);
      p.elevation_rad = set.grid.preferred(u, 1);
      p.distance_mu = set.grid.preferred(u, 2);
      set.placements.push_back(p);
    }
  } else {
    throw InputError(SourceLocation{"", 0, "condition"},
                     "unknown condition '" + c.condition + "' (none, tilt, location)");
  }
  set.affordance_sees_condition = c.affordance_sees_condition && set.kind != ConditionKind::kNone;
  set.encode_var = c.obj_encode_var;
  set.affordance =
      set.affordance_sees_condition ? set.grid : GridLayer(std::vector<std::vector<double>>{{0.0}});
  for (const auto& p : set.placements) set.affordance_codes.push_back(encode_affordance(set, p));

  const bool training = c.test_conditions != "offgrid";
  const bool offgrid = c.test_conditions != "training";
  if (training) {
    for (int u = 0; u < set.size(); ++u) {
      TestCondition t;
      t.placement = set.placements[u];
      t.affordance_code = set.affordance_codes[u];
      t.on_grid = true;
      t.training_index = u;
      const auto ijk = set.grid.coords(u);
      for (int d = 0; d < 3; ++d) t.grid_position[d] = ijk[d];
      set.tests.push_back(std::move(t));
    }
    set.training_tests = set.size();
  }
  if (offgrid) {
    ILGM_DEMAND(set.kind != ConditionKind::kNone, "off-grid conditions without a condition grid");
    // Positions along each dimension: the dual grid (see ConditionSet::tests).
    std::array<std::vector<double>, 3> positions;
    for (int d = 0; d < 3; ++d) {
      const int n = set.grid.length(d);
      if (n < 2) {
        positions[d] = {0.0};
      } else {
        for (int i = 0; i <= n; ++i) positions[d].push_back(double(i) - 0.5);
      }
    }
    auto value_at = [&set](int d, double position) {
      const auto& axis = set.grid.axis(d);
      if (axis.size() < 2) return axis.front();
      const double step = (axis.back() - axis.front()) / static_cast<double>(axis.size() - 1);
      return axis.front() + position * step;
    };
    for (double p0 : positions[0]) {
      for (double p1 : positions[1]) {
        for (double p2 : positions[2]) {
          TestCondition t;
          t.placement = base;
          t.on_grid = false;
          t.grid_position = {p0, p1, p2};
          if (set.kind == ConditionKind::kTilt) {
            t.placement.tilt_rad = value_at(0, p0);
          } else {
            t.placement.azimuth_rad = value_at(0, p0);
            t.placement.elevation_rad = value_at(1, p1);
            t.placement.distance_mu = value_at(2, p2);
          }
          t.affordance_code = encode_affordance(set, t.placement);
          set.tests.push_back(std::move(t));
        }
      }
    }
  }
  return set;
}

SparseCode encode_affordance(const ConditionSet& set, const sim::Condition& placement) {
  SparseCode code;
  if (!set.affordance_sees_condition) {
    code.units = {0};
    code.values = {1.0};
    return code;
  }
  const GridLayer& A = set.affordance;
  if (set.kind == ConditionKind::kTilt) {
    const double x = A.grid_position(0, placement.tilt_rad);
    const int unit = std::clamp(static_cast<int>(std::lround(x)), 0, A.length(0) - 1);
    code.units = {unit};
    code.values = {1.0};
    return code;
  }
  // Location: Gaussian bump over the grid around the placement's fractional grid position.
  const std::array<double, 3> centre_pos{A.grid_position(0, placement.azimuth_rad),
                                         A.grid_position(1, placement.elevation_rad),
                                         A.grid_position(2, placement.distance_mu)};
  if (set.encode_var <= 0.0) {
    std::array<int, 3> nearest{};
    for (int d = 0; d < 3; ++d) {
      nearest[d] = std::clamp(static_cast<int>(std::lround(centre_pos[d])), 0, A.length(d) - 1);
    }
    code.units = {A.unit(nearest)};
    code.values = {1.0};
    return code;
  }
  for (int u = 0; u < A.size(); ++u) {
    const auto ijk = A.coords(u);
    double d2 = 0.0;
    for (int d = 0; d < 3; ++d) d2 += (ijk[d] - centre_pos[d]) * (ijk[d] - centre_pos[d]);
    const double value = std::exp(-d2 / (2.0 * set.encode_var));
    if (value > 0.0) {
      code.units.push_back(u);
      code.values.push_back(value);
    }
  }
  ILGM_DEMAND(!code.units.empty(), "location far outside the affordance grid");
  return code;
}

}  // namespace ilgm::learn
