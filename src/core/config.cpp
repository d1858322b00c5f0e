#include "ilgm/core/config.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

namespace ilgm {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

KeySpec real_key(const char* name, const char* group, double Config::*field, double lo, double hi,
                 const char* unit, const char* meaning) {
  KeySpec k{name, group, ValueType::Real, unit, meaning, lo, hi, 0, {}, {}, {}};
  k.get = [field](const Config& c) { return Value(c.*field); };
  k.set = [field](Config& c, const Value& v) { c.*field = std::get<double>(v); };
  return k;
}

KeySpec int_key(const char* name, const char* group, std::int64_t Config::*field, double lo,
                double hi, const char* meaning) {
  KeySpec k{name, group, ValueType::Int, "", meaning, lo, hi, 0, {}, {}, {}};
  k.get = [field](const Config& c) { return Value(c.*field); };
  k.set = [field](Config& c, const Value& v) { c.*field = std::get<std::int64_t>(v); };
  return k;
}

KeySpec bool_key(const char* name, const char* group, bool Config::*field, const char* meaning) {
  KeySpec k{name, group, ValueType::Bool, "", meaning, 0, 1, 0, {}, {}, {}};
  k.get = [field](const Config& c) { return Value(c.*field); };
  k.set = [field](Config& c, const Value& v) { c.*field = std::get<bool>(v); };
  return k;
}

KeySpec string_key(const char* name, const char* group, std::string Config::*field,
                   std::vector<std::string> choices, const char* meaning) {
  KeySpec k{name, group, ValueType::String, "", meaning, 0, 0, 0, std::move(choices), {}, {}};
  k.get = [field](const Config& c) { return Value(c.*field); };
  k.set = [field](Config& c, const Value& v) { c.*field = std::get<std::string>(v); };
  return k;
}

template <std::size_t N>
KeySpec list_key(const char* name, const char* group, std::array<double, N> Config::*field,
                 double lo, double hi, const char* unit, const char* meaning) {
  KeySpec k{name, group, ValueType::RealList, unit, meaning, lo, hi, N, {}, {}, {}};
  k.get = [field](const Config& c) {
    const auto& a = c.*field;
    return Value(std::vector<double>(a.begin(), a.end()));
  };
  k.set = [field](Config& c, const Value& v) {
    const auto& list = std::get<std::vector<double>>(v);
    std::copy(list.begin(), list.end(), (c.*field).begin());
  };
  return k;
}

std::vector<KeySpec> build_keys() {
  using C = Config;
  std::vector<KeySpec> k;
  // session
  k.push_back(int_key("MAXBABBLE", "session", &C::MAXBABBLE, 1, 1e9, "attempts in a learning session"));
  k.push_back(int_key("MAXROTATE", "session", &C::MAXROTATE, 1, 1e6, "wrist-rotation trials per approach (paper's N/A = 1)"));
  k.push_back(int_key("MAXREACH", "session", &C::MAXREACH, 1, 1e9, "approaches per input condition (paper's N/A = 1)"));
  k.push_back(real_key("Randomness", "session", &C::Randomness, 0, 1, "", "alpha: probability of a uniform pick instead of sampling the learned distribution"));
  k.push_back(real_key("eta", "session", &C::eta, 0, 1e3, "", "base learning rate: eta_AR = eta_VR = eta_HR = eta, eta_AV = eta_AH = eta/MAXROTATE"));
  k.push_back(real_key("eta_AH_factor", "session", &C::eta_AH_factor, 0, 1e3, "", "extra factor on eta_AH (the original simulator used 5)"));
  k.push_back(real_key("negReinforcement", "session", &C::negReinforcement, -10, 0, "", "rs_neg: reward of a failed grasp"));
  k.push_back(real_key("reach_fail_factor", "session", &C::reach_fail_factor, 0, 1e3, "", "reach-1 failure gives factor*rs_neg to A->H only"));
  k.push_back(real_key("costThreshold", "session", &C::costThreshold, 0, 1e3, "", "E threshold: a grasp succeeds when E < costThreshold; reward reward_base - E"));
  k.push_back(real_key("reward_base", "session", &C::reward_base, -1e6, 1e6, "", "reward of a stable grasp is reward_base - E (MODEL.md 4.10: 1.5)"));
  k.push_back(string_key("sampler", "session", &C::sampler, {"categorical", "firing"}, "how a unit is drawn from a layer's distribution"));
  // MODEL.md §5.4 says "every row uniform and L2-normalized". Read as each post-synaptic unit's
  // incoming row ("fan_in", the first implementation), every A->H/V weight is 1 (A has one unit
  // in SE1/SE2): normalization does nothing, a success's 0.5*(1.5-E) is lost among 1000 H units
  // of weight 1, and SE1a needed ~10000 attempts to rise from 11% to 62%. Read as the row a
  // one-hot input unit projects onto the layer ("fan_out", as stored pre x post), the initial
  // drive W a is a unit vector and SE1a learns within its 1000 attempts as the paper reports.
  k.push_back(string_key("initial_weights", "session", &C::initial_weights, {"fan_out", "fan_in"}, "initial weight rows, uniform and L2-normalized over: fan_out = each pre-synaptic unit's weights onto the layer (1/sqrt(post units)); fan_in = each post-synaptic unit's inputs (1/sqrt(pre units))"));
  k.push_back(int_key("firing_max_tries", "session", &C::firing_max_tries, 1, 1000, "'firing' sampler: rounds before a uniform pick"));
  k.push_back(bool_key("use_VR", "session", &C::use_VR, "V->R connection conditions the wrist rotation"));
  k.push_back(bool_key("auto_hand_orientation", "session", &C::auto_hand_orientation, "no R layer: automatic palm orientation during the approach (SE1a)"));
  k.push_back(real_key("rot_gaussian_var", "session", &C::rot_gaussian_var, 1e-6, 1e6, "grid steps^2", "GVAR of R's Gaussian-ball output code"));
  k.push_back(string_key("Reach2Target", "session", &C::Reach2Target, {"INDEX0", "INDEX1", "INDEX2", "MIDDLE0", "MIDDLE1", "MIDDLE2", "THUMB0", "THUMB1", "THUMB2"}, "hand point driven to the object in reach 2 (0 knuckle, 1 middle joint, 2 tip)"));
  k.push_back(int_key("snapshot_every", "session", &C::snapshot_every, 1, 1e9, "weight snapshot and test-mode evaluation every N attempts (and at the end)"));
  k.push_back(int_key("curve_block", "session", &C::curve_block, 1, 1e9, "attempts per learning-curve block"));
  k.push_back(int_key("test_attempts", "session", &C::test_attempts, 1, 1e7, "attempts per test-mode evaluation (alpha = 0, learning off)"));
  k.push_back(string_key("test_conditions", "session", &C::test_conditions, {"training", "offgrid", "both"}, "conditions of each test-mode evaluation: training (the learning conditions), offgrid (between and just outside the condition grid's nodes, never trained) or both; test_attempts trials per set"));
  k.push_back(bool_key("re_enclose", "session", &C::re_enclose, "the original's repeated re-enclosure: a touched grasp is closed again, evaluated again and learned from again re_enclose_repeats times"));
  k.push_back(int_key("re_enclose_repeats", "session", &C::re_enclose_repeats, 1, 1000, "extra evaluations and reinforcements of a touched grasp when re_enclose (the original: about 29)"));
  k.push_back(bool_key("record_attempts", "output", &C::record_attempts, "keep the per-attempt table"));
  k.push_back(int_key("posture_samples", "output", &C::posture_samples, 0, 1e6, "final hand postures of successful grasps kept for pictures"));
  k.push_back(int_key("fail_at_attempt", "testing", &C::fail_at_attempt, -1, 1e9, "fault switch for tests: the run fails at this attempt (-1 off)"));
  // layers
  k.push_back(int_key("hand_locMER_code_len", "layers", &C::hand_locMER_code_len, 1, 1000, "H layer units along azimuth"));
  k.push_back(int_key("hand_locPAR_code_len", "layers", &C::hand_locPAR_code_len, 1, 1000, "H layer units along elevation"));
  k.push_back(int_key("hand_locRAD_code_len", "layers", &C::hand_locRAD_code_len, 1, 1000, "H layer units along radius"));
  k.push_back(int_key("hand_rotBANK_code_len", "layers", &C::hand_rotBANK_code_len, 1, 1000, "R layer units along bank (pronation/supination)"));
  k.push_back(int_key("hand_rotPITCH_code_len", "layers", &C::hand_rotPITCH_code_len, 1, 1000, "R layer units along pitch (extension/flexion)"));
  k.push_back(int_key("hand_rotHEADING_code_len", "layers", &C::hand_rotHEADING_code_len, 1, 1000, "R layer units along heading (radial/ulnar deviation)"));
  k.push_back(int_key("virtual_finger_code_len", "layers", &C::virtual_finger_code_len, 1, 1000, "V layer units (v from 0 to 1)"));
  k.push_back(list_key("hand_locMER_range_deg", "layers", &C::hand_locMER_range_deg, -360, 360, "deg", "azimuth range of H's preferred values"));
  k.push_back(list_key("hand_locPAR_range_deg", "layers", &C::hand_locPAR_range_deg, -90, 90, "deg", "elevation range of H's preferred values"));
  k.push_back(list_key("hand_locRAD_range", "layers", &C::hand_locRAD_range, 0, 1e5, "mu", "radius range of H's preferred values"));
  k.push_back(real_key("hand_locRAD_single", "layers", &C::hand_locRAD_single, 0, 1e5, "mu", "via-point radius when H has one RAD unit"));
  k.push_back(list_key("hand_rotBANK_range_deg", "layers", &C::hand_rotBANK_range_deg, -360, 360, "deg", "bank range of R's preferred values"));
  k.push_back(list_key("hand_rotPITCH_range_deg", "layers", &C::hand_rotPITCH_range_deg, -360, 360, "deg", "pitch range of R's preferred values"));
  k.push_back(list_key("hand_rotHEADING_range_deg", "layers", &C::hand_rotHEADING_range_deg, -360, 360, "deg", "heading range of R's preferred values (one unit -> 0)"));
  // condition
  k.push_back(string_key("condition", "condition", &C::condition, {"none", "tilt", "location"}, "what changes between input conditions"));
  k.push_back(bool_key("affordance_sees_condition", "condition", &C::affordance_sees_condition, "A encodes the condition (SE3b, SE4); false: existence only"));
  k.push_back(int_key("tilt_code_len", "condition", &C::tilt_code_len, 1, 1000, "tilt units (conditions) between minTILT and maxTILT"));
  k.push_back(real_key("minTILT", "condition", &C::minTILT, -180, 180, "deg", "smallest object tilt about the forward axis"));
  k.push_back(real_key("maxTILT", "condition", &C::maxTILT, -180, 180, "deg", "largest object tilt about the forward axis"));
  k.push_back(int_key("obj_locMER_code_len", "condition", &C::obj_locMER_code_len, 1, 1000, "object-location units along azimuth (SE4)"));
  k.push_back(int_key("obj_locPAR_code_len", "condition", &C::obj_locPAR_code_len, 1, 1000, "object-location units along elevation (SE4)"));
  k.push_back(int_key("obj_locRAD_code_len", "condition", &C::obj_locRAD_code_len, 1, 1000, "object-location units along radius (SE4)"));
  k.push_back(list_key("obj_locMER_range_deg", "condition", &C::obj_locMER_range_deg, -180, 180, "deg", "object azimuth range (SE4)"));
  k.push_back(list_key("obj_locPAR_range_deg", "condition", &C::obj_locPAR_range_deg, -90, 90, "deg", "object elevation range (SE4)"));
  k.push_back(list_key("obj_locRAD_range", "condition", &C::obj_locRAD_range, 0, 1e5, "mu", "object distance range (SE4)"));
  k.push_back(real_key("obj_encode_var", "condition", &C::obj_encode_var, 0, 1e6, "grid steps^2", "variance of A's Gaussian location bump (SE4)"));
  // object
  k.push_back(string_key("object", "object", &C::object, {"sphere", "cylinder", "coin", "plate", "cube"}, "the object to grasp"));
  k.push_back(real_key("sphere_radius", "object", &C::sphere_radius, 1e-3, 1e5, "mu", "sphere radius"));
  k.push_back(real_key("cylinder_radius", "object", &C::cylinder_radius, 1e-3, 1e5, "mu", "cylinder (rod) radius"));
  k.push_back(real_key("cylinder_length", "object", &C::cylinder_length, 1e-3, 1e5, "mu", "cylinder length (axis left-right at tilt 0)"));
  k.push_back(real_key("coin_radius", "object", &C::coin_radius, 1e-3, 1e5, "mu", "coin radius"));
  k.push_back(real_key("coin_thickness", "object", &C::coin_thickness, 1e-3, 1e5, "mu", "coin thickness"));
  k.push_back(list_key("plate_size", "object", &C::plate_size, 1e-3, 1e5, "mu", "plate box sides (forward, left, up)"));
  k.push_back(real_key("cube_side", "object", &C::cube_side, 1e-3, 1e5, "mu", "cube side"));
  k.push_back(real_key("object_azimuth_deg", "object", &C::object_azimuth_deg, -180, 180, "deg", "object centre azimuth from the shoulder"));
  k.push_back(real_key("object_elevation_deg", "object", &C::object_elevation_deg, -90, 90, "deg", "object centre elevation from the shoulder"));
  k.push_back(real_key("object_distance", "object", &C::object_distance, 0, 1e5, "mu", "object centre distance from the shoulder"));
  k.push_back(real_key("object_tilt_deg", "object", &C::object_tilt_deg, -180, 180, "deg", "object tilt about the forward axis when the condition is not tilt"));
  // arm and hand
  k.push_back(real_key("upper_arm_length", "arm", &C::upper_arm_length, 1e-3, 1e5, "mu", "shoulder to elbow"));
  k.push_back(real_key("forearm_length", "arm", &C::forearm_length, 1e-3, 1e5, "mu", "elbow to wrist"));
  k.push_back(list_key("knuckle_index_rd", "arm", &C::knuckle_index_rd, -1e4, 1e4, "mu", "index MCP (radial, distal) from the wrist"));
  k.push_back(list_key("knuckle_middle_rd", "arm", &C::knuckle_middle_rd, -1e4, 1e4, "mu", "middle MCP (radial, distal) from the wrist"));
  k.push_back(list_key("knuckle_ring_rd", "arm", &C::knuckle_ring_rd, -1e4, 1e4, "mu", "ring MCP (radial, distal) from the wrist"));
  k.push_back(list_key("knuckle_little_rd", "arm", &C::knuckle_little_rd, -1e4, 1e4, "mu", "little MCP (radial, distal) from the wrist"));
  k.push_back(list_key("phalanges_index", "arm", &C::phalanges_index, 1e-3, 1e4, "mu", "index proximal, distal phalanx lengths"));
  k.push_back(list_key("phalanges_middle", "arm", &C::phalanges_middle, 1e-3, 1e4, "mu", "middle proximal, distal phalanx lengths"));
  k.push_back(list_key("phalanges_ring", "arm", &C::phalanges_ring, 1e-3, 1e4, "mu", "ring proximal, distal phalanx lengths"));
  k.push_back(list_key("phalanges_little", "arm", &C::phalanges_little, 1e-3, 1e4, "mu", "little proximal, distal phalanx lengths"));
  k.push_back(list_key("thumb_base_rd", "arm", &C::thumb_base_rd, -1e4, 1e4, "mu", "thumb CMC (radial, distal) from the wrist"));
  k.push_back(list_key("phalanges_thumb", "arm", &C::phalanges_thumb, 1e-3, 1e4, "mu", "thumb metacarpal, proximal, distal lengths"));
  k.push_back(real_key("phalanx_radius", "arm", &C::phalanx_radius, 1e-3, 1e4, "mu", "capsule radius of every phalanx"));
  k.push_back(real_key("palm_thickness", "arm", &C::palm_thickness, 1e-3, 1e4, "mu", "thickness of the palm slab"));
  k.push_back(list_key("shoulder_flex_limits_deg", "arm", &C::shoulder_flex_limits_deg, -360, 360, "deg", "shoulder flexion/extension limits"));
  k.push_back(list_key("shoulder_abd_limits_deg", "arm", &C::shoulder_abd_limits_deg, -360, 360, "deg", "shoulder abduction/adduction limits"));
  k.push_back(list_key("shoulder_rot_limits_deg", "arm", &C::shoulder_rot_limits_deg, -360, 360, "deg", "humeral rotation limits"));
  k.push_back(list_key("elbow_limits_deg", "arm", &C::elbow_limits_deg, -360, 360, "deg", "elbow flexion limits (0 = straight)"));
  k.push_back(list_key("wrist_pitch_limits_deg", "arm", &C::wrist_pitch_limits_deg, -360, 360, "deg", "wrist extension/flexion limits"));
  k.push_back(list_key("wrist_heading_limits_deg", "arm", &C::wrist_heading_limits_deg, -360, 360, "deg", "wrist radial/ulnar deviation limits"));
  k.push_back(list_key("wrist_bank_limits_deg", "arm", &C::wrist_bank_limits_deg, -360, 360, "deg", "pronation/supination limits"));
  k.push_back(list_key("finger_limits_deg", "arm", &C::finger_limits_deg, -360, 360, "deg", "MCP and distal limits of index, middle, ring, little"));
  k.push_back(list_key("thumb_cmc_flex_limits_deg", "arm", &C::thumb_cmc_flex_limits_deg, -360, 360, "deg", "thumb CMC flexion limits"));
  k.push_back(list_key("thumb_cmc_abd_limits_deg", "arm", &C::thumb_cmc_abd_limits_deg, -360, 360, "deg", "thumb CMC abduction limits"));
  k.push_back(list_key("thumb_mcp_limits_deg", "arm", &C::thumb_mcp_limits_deg, -360, 360, "deg", "thumb MCP limits (IP coupled)"));
  k.push_back(list_key("start_arm_deg", "arm", &C::start_arm_deg, -360, 360, "deg", "start posture: shoulder flex, abd, rot, elbow"));
  k.push_back(list_key("start_wrist_deg", "arm", &C::start_wrist_deg, -360, 360, "deg", "start posture: wrist pitch, heading, bank"));
  // reach
  k.push_back(string_key("ik_method", "reach", &C::ik_method, {"jacobian_transpose", "dls"}, "inverse-kinematics update rule"));
  k.push_back(real_key("ik_gain", "reach", &C::ik_gain, 0, 1, "rad/mu^2", "Jacobian-transpose gain"));
  k.push_back(real_key("ik_max_step", "reach", &C::ik_max_step, 1e-6, 3.15, "rad", "per-joint step clamp"));
  k.push_back(real_key("ik_tolerance", "reach", &C::ik_tolerance, 1e-6, 1e4, "mu", "reach success distance"));
  k.push_back(int_key("reach1_max_iter", "reach", &C::reach1_max_iter, 1, 1e6, "IK iterations of reach 1 (to the via point)"));
  k.push_back(int_key("reach2_max_iter", "reach", &C::reach2_max_iter, 1, 1e6, "IK iterations of reach 2 (the approach)"));
  k.push_back(real_key("ik_dls_damping", "reach", &C::ik_dls_damping, 0, 1e6, "mu", "damped-least-squares damping lambda"));
  k.push_back(int_key("backoff_steps", "reach", &C::backoff_steps, 1, 1000, "blended steps of the back-off to the last contact-free pose"));
  k.push_back(string_key("via_inside", "reach", &C::via_inside, {"retreat", "fail"}, "hand inside the object at the via point: retreat outward until free, or fail (hand_in_object)"));
  k.push_back(real_key("via_retreat_step", "reach", &C::via_retreat_step, 1e-3, 1e5, "mu", "wrist step of the retreat from inside the object"));
  k.push_back(real_key("via_retreat_max", "reach", &C::via_retreat_max, 0, 1e6, "mu", "farthest retreat beyond the via point before hand_in_object"));
  // enclosure
  k.push_back(list_key("enclose_rates_thumb", "enclosure", &C::enclose_rates_thumb, 0, 100, "", "closing rates: thumb CMC flex, CMC abd, MCP"));
  k.push_back(list_key("enclose_rates_index", "enclosure", &C::enclose_rates_index, 0, 100, "", "closing rates: index MCP, distal"));
  k.push_back(list_key("enclose_rates_other", "enclosure", &C::enclose_rates_other, 0, 100, "", "closing rates: middle, ring, little MCP, distal"));
  k.push_back(real_key("enclose_step", "enclosure", &C::enclose_step, 1e-6, 3.15, "rad", "closing step factor"));
  k.push_back(int_key("enclose_max_steps", "enclosure", &C::enclose_max_steps, 1, 1e5, "closing steps at most"));
  k.push_back(string_key("enclosure_mode", "enclosure", &C::enclosure_mode, {"preshape", "none"}, "preshape: v closes the fingers during the approach; none: v unused"));
  k.push_back(real_key("preshape_gain", "enclosure", &C::preshape_gain, 0, 100, "", "pre-contact closing per approach step at v = 1, in closing steps"));
  // stability
  k.push_back(real_key("contact_tolerance", "stability", &C::contact_tolerance, 0, 1e3, "mu", "a segment this close to the object touches it"));
  k.push_back(real_key("palmThreshold", "stability", &C::palmThreshold, 0, 1e5, "mu", "palm acts as a virtual finger within this distance of the object"));
  k.push_back(string_key("palm_rule", "stability", &C::palm_rule, {"counteract", "push", "geometric"}, "palm as virtual finger: counteract the fingers' net push either way; push back only when they push toward it; or geometric (the original simulator's: within palmThreshold by distance alone, pushing away from the palm)"));
  k.push_back(real_key("palm_min_force", "stability", &C::palm_min_force, 0, 1e6, "", "lower bound of the palm's force magnitude (0: free; the original simulator: 1)"));
  k.push_back(real_key("torque_scale", "stability", &C::torque_scale, 1e-6, 1e9, "mu", "net torque is divided by this"));
  k.push_back(real_key("slipCost", "stability", &C::slipCost, 0, 1e6, "", "weight of the slip term of E"));
  k.push_back(real_key("friction_coeff", "stability", &C::friction_coeff, 0, 1e3, "", "slip counts where tangential/normal exceeds this"));
  k.push_back(string_key("force_search", "stability", &C::force_search, {"stochastic", "deterministic"}, "minimizer of E over contact force magnitudes"));
  k.push_back(int_key("newton_MAX_IT", "stability", &C::newton_MAX_IT, 1, 1e8, "iterations of the stochastic force search"));
  k.push_back(real_key("force_search_target", "stability", &C::force_search_target, 0, 1e6, "", "stochastic search stops at E <= this"));
  k.push_back(list_key("force_init_range", "stability", &C::force_init_range, 1, 1e6, "", "initial force magnitudes drawn from [lo, hi)"));
  k.push_back(list_key("force_perturb_range", "stability", &C::force_perturb_range, 0, 1e6, "", "perturbation size of one force, drawn from [lo, hi)"));
  return k;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& ch : out) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return out;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string range_text(const KeySpec& k) {
  std::ostringstream out;
  out << '[' << k.min << ", " << k.max << ']';
  return out.str();
}

}  // namespace

const std::vector<KeySpec>& config_keys() {
  static const std::vector<KeySpec> keys = build_keys();
  return keys;
}

const KeySpec* find_key(std::string_view name) {
  static const std::map<std::string, const KeySpec*, std::less<>> index = [] {
    std::map<std::string, const KeySpec*, std::less<>> m;
    for (const auto& k : config_keys()) m.emplace(k.name, &k);
    return m;
  }();
  const auto it = index.find(name);
  return it == index.end() ? nullptr : it->second;
}

std::string nearest_key(std::string_view name) {
  const std::string target = lower(name);
  std::string best;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (const auto& k : config_keys()) {
    const std::size_t d = edit_distance(target, lower(k.name));
    if (d < best_distance) {
      best_distance = d;
      best = k.name;
    }
  }
  return best;
}

std::string type_name(ValueType type) {
  switch (type) {
    case ValueType::Bool: return "boolean";
    case ValueType::Int: return "integer";
    case ValueType::Real: return "number";
    case ValueType::String: return "string";
    case ValueType::RealList: return "list of numbers";
  }
  return "?";
}

std::string format_value(const Value& value) {
  std::ostringstream out;
  out.precision(17);
  std::visit(
      [&out](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) {
          out << (v ? "true" : "false");
        } else if constexpr (std::is_same_v<T, std::string>) {
          out << '"' << v << '"';
        } else if constexpr (std::is_same_v<T, std::vector<double>>) {
          out << '[';
          for (std::size_t i = 0; i < v.size(); ++i) out << (i ? ", " : "") << nlohmann::json(v[i]).dump();
          out << ']';
        } else if constexpr (std::is_same_v<T, double>) {
          out << nlohmann::json(v).dump();
        } else {
          out << v;
        }
      },
      value);
  return out.str();
}

void set_value(Config& config, std::string_view key, const Value& value, SourceLocation where) {
  where.key = std::string(key);
  const KeySpec* spec = find_key(key);
  if (spec == nullptr) {
    throw InputError(where, "unknown key (did you mean '" + nearest_key(key) + "'?)");
  }
  auto wrong_type = [&] {
    throw InputError(where, "wrong type: expected " + type_name(spec->type) +
                                (spec->type == ValueType::RealList
                                     ? " of length " + std::to_string(spec->list_length)
                                     : std::string()) +
                                ", got " + format_value(value));
  };
  auto check_range = [&](double x) {
    if (!(x >= spec->min && x <= spec->max)) {  // also rejects NaN
      std::ostringstream msg;
      msg.precision(17);
      msg << "value " << x << " out of range " << range_text(*spec);
      throw InputError(where, msg.str());
    }
  };
  switch (spec->type) {
    case ValueType::Bool:
      if (!std::holds_alternative<bool>(value)) wrong_type();
      spec->set(config, value);
      return;
    case ValueType::Int: {
      if (!std::holds_alternative<std::int64_t>(value)) wrong_type();
      check_range(static_cast<double>(std::get<std::int64_t>(value)));
      spec->set(config, value);
      return;
    }
    case ValueType::Real: {
      double x = 0;
      if (std::holds_alternative<double>(value)) {
        x = std::get<double>(value);
      } else if (std::holds_alternative<std::int64_t>(value)) {
        x = static_cast<double>(std::get<std::int64_t>(value));
      } else {
        wrong_type();
      }
      check_range(x);
      spec->set(config, Value(x));
      return;
    }
    case ValueType::String: {
      if (!std::holds_alternative<std::string>(value)) wrong_type();
      const auto& s = std::get<std::string>(value);
      if (std::find(spec->choices.begin(), spec->choices.end(), s) == spec->choices.end()) {
        std::string allowed;
        for (const auto& c : spec->choices) allowed += (allowed.empty() ? "" : ", ") + c;
        throw InputError(where, "value \"" + s + "\" is not one of: " + allowed);
      }
      spec->set(config, value);
      return;
    }
    case ValueType::RealList: {
      if (!std::holds_alternative<std::vector<double>>(value)) wrong_type();
      const auto& list = std::get<std::vector<double>>(value);
      if (list.size() != spec->list_length) wrong_type();
      for (double x : list) check_range(x);
      spec->set(config, value);
      return;
    }
  }
}

Value get_value(const Config& config, std::string_view key) {
  const KeySpec* spec = find_key(key);
  if (spec == nullptr) {
    throw InputError(SourceLocation{"", 0, std::string(key)},
                     "unknown key (did you mean '" + nearest_key(key) + "'?)");
  }
  return spec->get(config);
}

Value parse_value_text(const KeySpec& spec, std::string_view text_in, const SourceLocation& where) {
  std::string text(text_in);
  auto fail = [&] {
    throw InputError(where, "cannot read '" + text + "' as " + type_name(spec.type));
  };
  auto parse_double = [&](const std::string& s) {
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(s, &used);
    } catch (...) {
      fail();
    }
    while (used < s.size() && std::isspace(static_cast<unsigned char>(s[used]))) ++used;
    if (used != s.size()) fail();
    return x;
  };
  switch (spec.type) {
    case ValueType::Bool:
      if (text == "true" || text == "1") return true;
      if (text == "false" || text == "0") return false;
      fail();
      break;
    case ValueType::Int: {
      std::size_t used = 0;
      long long x = 0;
      try {
        x = std::stoll(text, &used);
      } catch (...) {
        fail();
      }
      if (used != text.size()) fail();
      return static_cast<std::int64_t>(x);
    }
    case ValueType::Real:
      return parse_double(text);
    case ValueType::String:
      if (text.size() >= 2 && text.front() == '"' && text.back() == '"') {
        return text.substr(1, text.size() - 2);
      }
      return text;
    case ValueType::RealList: {
      std::string body = text;
      if (!body.empty() && body.front() == '[') body.erase(0, 1);
      if (!body.empty() && body.back() == ']') body.pop_back();
      std::vector<double> list;
      std::stringstream in(body);
      std::string item;
      while (std::getline(in, item, ',')) list.push_back(parse_double(item));
      return list;
    }
  }
  fail();
  return false;
}

std::int64_t snapshot_count(const Config& c) {
  const std::int64_t every = std::max<std::int64_t>(c.snapshot_every, 1);
  return c.MAXBABBLE / every + 1 + (c.MAXBABBLE % every != 0 ? 1 : 0);
}

void validate(const Config& c, SourceLocation where) {
  auto fail = [&](const char* key, const std::string& message) {
    where.key = key;
    throw InputError(where, message);
  };
  if (c.snapshot_every > c.MAXBABBLE) fail("snapshot_every", "must not exceed MAXBABBLE (" + std::to_string(c.MAXBABBLE) + ")");
  if (c.curve_block > c.MAXBABBLE) fail("curve_block", "must not exceed MAXBABBLE (" + std::to_string(c.MAXBABBLE) + ")");
  if (c.minTILT > c.maxTILT) fail("minTILT", "must not exceed maxTILT");
  if (c.condition == "none" && c.affordance_sees_condition) fail("affordance_sees_condition", "needs a condition (tilt or location)");
  if (c.test_conditions != "training") {
    if (c.condition == "none") fail("test_conditions", "off-grid conditions need a condition (tilt or location)");
    if (c.condition == "tilt" && c.tilt_code_len < 2) fail("test_conditions", "off-grid tilts need tilt_code_len >= 2");
    if (c.condition == "location" && c.obj_locMER_code_len < 2 && c.obj_locPAR_code_len < 2 && c.obj_locRAD_code_len < 2)
      fail("test_conditions", "off-grid locations need two units along an obj_loc dimension");
  }
  if (c.force_init_range[0] > c.force_init_range[1]) fail("force_init_range", "lower bound above upper bound");
  if (c.force_perturb_range[0] > c.force_perturb_range[1]) fail("force_perturb_range", "lower bound above upper bound");
  if (c.hand_locRAD_range[0] > c.hand_locRAD_range[1]) fail("hand_locRAD_range", "lower bound above upper bound");
  for (const auto* key : {"shoulder_flex_limits_deg", "shoulder_abd_limits_deg", "shoulder_rot_limits_deg",
                          "elbow_limits_deg", "wrist_pitch_limits_deg", "wrist_heading_limits_deg",
                          "wrist_bank_limits_deg", "finger_limits_deg", "thumb_cmc_flex_limits_deg",
                          "thumb_cmc_abd_limits_deg", "thumb_mcp_limits_deg"}) {
    const auto limits = std::get<std::vector<double>>(get_value(c, key));
    if (limits[0] > limits[1]) fail(key, "lower limit above upper limit");
  }
}

std::string canonical_json(const Config& config) {
  nlohmann::json j = nlohmann::json::object();  // std::map-backed: keys come out sorted
  for (const auto& k : config_keys()) {
    std::visit([&](const auto& v) { j[k.name] = v; }, k.get(config));
  }
  return j.dump();
}

Config config_from_json(std::string_view text, const SourceLocation& where) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw InputError(where, std::string("configuration is not valid JSON: ") + e.what());
  }
  if (!j.is_object()) throw InputError(where, "configuration JSON is not an object");
  Config c;
  for (auto it = j.begin(); it != j.end(); ++it) {
    Value v;
    const auto& x = it.value();
    if (x.is_boolean()) v = x.get<bool>();
    else if (x.is_number_integer()) v = x.get<std::int64_t>();
    else if (x.is_number()) v = x.get<double>();
    else if (x.is_string()) v = x.get<std::string>();
    else if (x.is_array()) v = x.get<std::vector<double>>();
    else throw InputError(SourceLocation{where.file, where.line, it.key()}, "unsupported JSON value");
    set_value(c, it.key(), v, where);
  }
  return c;
}

// ---- presets ---------------------------------------------------------------------------------

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> names{"SE1a", "SE1b", "SE2", "SE3a", "SE3b", "SE4"};
  return names;
}

std::string preset_description(std::string_view name) {
  if (name == "SE1a") return "sphere; automatic hand orientation, no R: reaching yields power grasps";
  if (name == "SE1b") return "sphere; wrist rotation R learned";
  if (name == "SE2") return "coin, index fingertip as reach target: precision and side grips";
  if (name == "SE3a") return "cylinder tilted 0..90 deg; A carries no tilt (poor vision)";
  if (name == "SE3b") return "cylinder tilted 0..90 deg; A encodes the tilt in 10 units";
  if (name == "SE4") return "sphere on a 10 x 10 grid of locations; A encodes the location";
  return "";
}

Config preset(std::string_view name) {
  Config c;
  // Paper Appendix 3, tables a-e. "N/A" entries: MAXROTATE = MAXREACH = 1, no R layer.
  if (name == "SE1a") {
    c.object = "sphere";
    c.auto_hand_orientation = true;
    c.hand_rotBANK_code_len = c.hand_rotPITCH_code_len = c.hand_rotHEADING_code_len = 1;
    c.hand_locMER_code_len = c.hand_locPAR_code_len = c.hand_locRAD_code_len = 10;
    c.MAXREACH = 1;
    c.MAXROTATE = 1;
    c.MAXBABBLE = 1000;
    c.Reach2Target = "INDEX0";
    c.costThreshold = 0.75;
    c.palmThreshold = 125;
    c.negReinforcement = -0.1;
    c.Randomness = 0.85;
    c.snapshot_every = 100;
    c.curve_block = 100;
  } else if (name == "SE1b") {
    c.object = "sphere";
    c.hand_rotBANK_code_len = 11;
    c.hand_rotPITCH_code_len = 11;
    c.hand_rotHEADING_code_len = 6;
    c.hand_locMER_code_len = 6;
    c.hand_locPAR_code_len = 6;
    c.hand_locRAD_code_len = 1;
    c.MAXREACH = 1;
    c.MAXROTATE = 55;
    c.MAXBABBLE = 10000;
    c.Reach2Target = "INDEX0";
    c.costThreshold = 0.75;
    c.palmThreshold = 125;
    c.negReinforcement = -0.1;
    c.Randomness = 0.95;
    c.snapshot_every = 1000;
    c.curve_block = 500;
  } else if (name == "SE2") {
    c.object = "coin";
    c.hand_rotBANK_code_len = 9;
    c.hand_rotPITCH_code_len = 9;
    c.hand_rotHEADING_code_len = 1;
    c.hand_locMER_code_len = 7;
    c.hand_locPAR_code_len = 7;
    c.hand_locRAD_code_len = 1;
    c.MAXREACH = 1;
    c.MAXROTATE = 7;
    c.MAXBABBLE = 45000;
    c.Reach2Target = "INDEX2";
    c.costThreshold = 0.80;
    c.palmThreshold = 150;
    c.negReinforcement = -0.05;
    c.Randomness = 1.0;
    c.snapshot_every = 4500;
    c.curve_block = 1500;
  } else if (name == "SE3a" || name == "SE3b") {
    c.object = "cylinder";
    c.condition = "tilt";
    c.affordance_sees_condition = (name == "SE3b");
    c.hand_rotBANK_code_len = 12;
    c.hand_rotPITCH_code_len = 7;
    c.hand_rotHEADING_code_len = 1;
    c.hand_locMER_code_len = 5;
    c.hand_locPAR_code_len = 5;
    c.hand_locRAD_code_len = 5;
    c.MAXREACH = 1;
    c.MAXROTATE = 25;
    c.MAXBABBLE = 20000;
    c.Reach2Target = "MIDDLE0";
    c.costThreshold = 0.85;
    c.palmThreshold = 150;
    c.negReinforcement = -0.1;
    c.Randomness = 0.95;
    c.snapshot_every = 2000;
    c.curve_block = 1000;
    c.test_attempts = 200;
  } else if (name == "SE4") {
    c.object = "sphere";
    c.condition = "location";
    c.affordance_sees_condition = true;
    c.hand_rotBANK_code_len = 10;
    c.hand_rotPITCH_code_len = 7;
    c.hand_rotHEADING_code_len = 5;
    c.hand_locMER_code_len = 10;
    c.hand_locPAR_code_len = 10;
    c.hand_locRAD_code_len = 1;
    c.MAXREACH = 10;
    c.MAXROTATE = 30;
    c.MAXBABBLE = 10000;
    c.Reach2Target = "MIDDLE0";
    c.costThreshold = 0.75;
    c.palmThreshold = 128;
    c.negReinforcement = -0.1;
    c.Randomness = 1.0;
    c.snapshot_every = 1000;
    c.curve_block = 500;
    c.test_attempts = 200;
  } else {
    std::string best;
    std::size_t best_distance = std::numeric_limits<std::size_t>::max();
    for (const auto& p : preset_names()) {
      const std::size_t d = edit_distance(lower(name), lower(p));
      if (d < best_distance) best_distance = d, best = p;
    }
    throw InputError("unknown preset '" + std::string(name) + "' (did you mean '" + best +
                     "'? presets: SE1a, SE1b, SE2, SE3a, SE3b, SE4)");
  }
  return c;
}

}  // namespace ilgm
