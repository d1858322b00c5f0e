// ilgm/learn/layers.hpp — population-coded layers and the input conditions of a session.
//
// Every layer of the ILGM circuit is a grid of units over one to three dimensions; a unit's
// preferred value along each dimension is evenly spaced over that dimension's range
// (MODEL.md §5.1). The input conditions of a session (MODEL.md §5.5: a new object tilt in SE3, a
// new location in SE4) are the values of a grid of the same kind, and the Affordance layer A
// encodes them (or only "an object is there").
//
// Unit numbering of a grid with code lengths (n0, n1, n2): unit = (i0 * n1 + i1) * n2 + i2, the
// first dimension varies slowest, so numpy's `v.reshape(n0, n1, n2)` of any per-unit vector (or of
// a weight matrix's rows/columns) gives v[i0, i1, i2]. The dimensions are
//   H: (azimuth MER, elevation PAR, radius RAD), R: (bank, pitch, heading),
//   V: (v), A for "location": (azimuth, elevation, distance), A for "tilt": (tilt).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "ilgm/core/config.hpp"
#include "ilgm/core/units.hpp"
#include "ilgm/sim/environment.hpp"

namespace ilgm::learn {

/// Degrees to radians, degrees * (π / 180) (the one conversion of the learner; Config stores
/// degrees): ilgm/core/units.hpp's.
using ilgm::deg_to_rad;

/// Preferred values of `n` >= 1 units evenly spaced from `first` to `last` (first may exceed
/// last: R's bank runs 10 -> -180 deg). One unit gets `single` (MODEL.md §5.1: the range centre,
/// or a fixed default where the model names one).
std::vector<double> evenly_spaced(std::int64_t n, double first, double last, double single);

/// A grid of units with a preferred value per unit and dimension. Immutable once built.
/// A default-constructed GridLayer has no unit (R when the hand orients itself, SE1a).
class GridLayer {
 public:
  GridLayer() = default;
  /// `axes[d]` lists the preferred values along dimension d (1 to 3 dimensions, each >= 1
  /// value). Missing dimensions have one unit with preferred value 0.
  explicit GridLayer(const std::vector<std::vector<double>>& axes);

  int size() const { return size_; }         ///< number of units (0 for an absent layer)
  int length(int d) const { return n_[d]; }  ///< code length along dimension d (0..2)
  const std::vector<double>& axis(int d) const { return axes_[d]; }
  /// Unit index of grid coordinates (see the numbering above). Precondition: in range.
  int unit(const std::array<int, 3>& coords) const {
    return (coords[0] * n_[1] + coords[1]) * n_[2] + coords[2];
  }
  /// Grid coordinates of a unit. Precondition: 0 <= unit < size().
  std::array<int, 3> coords(int unit) const {
    return {unit / (n_[1] * n_[2]), (unit / n_[2]) % n_[1], unit % n_[2]};
  }
  /// Preferred value of `unit` along dimension `d`.
  double preferred(int unit, int d) const { return axes_[d][coords(unit)[d]]; }
  /// Squared grid distance between two units, in grid steps² (Σ_d (i_d − j_d)²).
  int grid_distance2(int unit_a, int unit_b) const;
  /// Fractional grid position of `value` along dimension d (0 at the first unit, 1 at the next,
  /// ...; not clamped). A dimension with one unit gives 0.
  double grid_position(int d, double value) const;

 private:
  std::array<std::vector<double>, 3> axes_;
  std::array<int, 3> n_{0, 0, 0};
  int size_ = 0;
};

/// A sparse activity vector: the nonzero entries of a layer's code (units ascending).
struct SparseCode {
  std::vector<int> units;
  std::vector<double> values;
};

/// What changes between input conditions (Config key `condition`).
enum class ConditionKind { kNone, kTilt, kLocation };

/// One condition test mode evaluates (Config key test_conditions).
struct TestCondition {
  sim::Condition placement;
  SparseCode affordance_code;  ///< A's input code for the placement (encode_affordance)
  bool on_grid = true;         ///< a training condition (its grid node); false: off-grid
  int training_index = -1;     ///< the training condition it is (on_grid only), else -1
  /// Fractional position on the condition grid along each dimension (0 at the first unit, 1 at
  /// the next, ...); 0 along dimensions with one unit.
  std::array<double, 3> grid_position{0.0, 0.0, 0.0};
};

/// The input conditions of a session and the Affordance layer that sees them (MODEL.md §5.1,
/// §5.5, §6). The conditions are the values of `grid` (one condition per grid unit):
///   kNone: one condition, the default placement (Config object_azimuth_deg,
///          object_elevation_deg, object_distance, object_tilt_deg);
///   kTilt: tilt_code_len tilts from minTILT to maxTILT (grid values in rad), default location;
///   kLocation: obj_locMER × obj_locPAR × obj_locRAD locations over the obj_loc ranges (grid
///          values: azimuth rad, elevation rad, distance mu), default tilt.
/// A has one unit ("an object is there", code 1 whatever the condition) unless
/// `affordance_sees_condition`; then it has one unit per condition and encodes it one-hot at the
/// nearest unit (tilt) or as a Gaussian bump exp(−D²/(2·obj_encode_var)), D² the squared grid
/// distance in grid steps, peak 1 at an on-grid location (location; obj_encode_var = 0: one-hot).
struct ConditionSet {
  ConditionKind kind = ConditionKind::kNone;
  GridLayer grid;                          ///< one unit per condition
  std::vector<sim::Condition> placements;  ///< per condition: the object placement
  GridLayer affordance;                    ///< the A layer (1 unit, or the same grid as `grid`)
  bool affordance_sees_condition = false;
  double encode_var = 1.0;                   ///< obj_encode_var, grid steps²
  std::vector<SparseCode> affordance_codes;  ///< per condition: A's input code
  /// What test mode evaluates: the training conditions (in their order) when test_conditions
  /// is "training" or "both", then the off-grid ones when it is "offgrid" or "both". Off-grid
  /// positions are the grid's dual grid: along every dimension with n >= 2 units, the n + 1
  /// positions −0.5, 0.5, …, n − 0.5 (between neighbouring nodes, and half a step outside the
  /// first and last); along a dimension with one unit, that unit's position 0.
  std::vector<TestCondition> tests;
  int training_tests = 0;  ///< tests[0 .. training_tests) are the training conditions

  int size() const { return grid.size(); }  ///< number of conditions (>= 1)
  int offgrid_tests() const { return static_cast<int>(tests.size()) - training_tests; }
};

/// Builds the conditions from `config` (keys condition, affordance_sees_condition, tilt_code_len,
/// minTILT, maxTILT, obj_loc*, obj_encode_var, object_*). Throws InputError on an unknown
/// condition name.
ConditionSet build_conditions(const Config& config);

/// A's input code for an arbitrary placement (also off the grid): tilt one-hot at the nearest
/// tilt unit; location a Gaussian bump centred at the placement's fractional grid position;
/// existence only: the single unit at 1. Entries that underflow to 0 are left out.
SparseCode encode_affordance(const ConditionSet& conditions, const sim::Condition& placement);

}  // namespace ilgm::learn
