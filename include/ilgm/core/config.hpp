// ilgm/core/config.hpp — every knob of ILGM in one configuration structure.
//
// Config holds every parameter of docs/MODEL.md and of the paper's tables (Appendix 3) with
// its default. Values are stored in the units a user writes them: lengths in model units (mu),
// angles in degrees (fields end in _deg; the simulation converts to radians once, when it builds
// its immutable model). Keys use the paper's own names where the paper has one (Randomness,
// negReinforcement, hand_rotBANK_code_len, MAXBABBLE, ...).
//
// The key registry (config_keys()) is the single description of every key: name, type, range,
// unit, meaning, and how to read and write it. Sweep files, `--set`, `ilgm presets`, the canonical
// JSON stored in every result file and the configuration hash are all built from it.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "ilgm/core/error.hpp"

namespace ilgm {

struct Config {
  // ---- learning session (MODEL.md §5.5, paper Appendix 3) ----------------------------------
  std::int64_t MAXBABBLE = 1000;     ///< attempts in a learning session
  std::int64_t MAXROTATE = 1;        ///< wrist trials per approach (N/A in the paper -> 1)
  std::int64_t MAXREACH = 1;         ///< approaches per input condition (N/A -> 1)
  double Randomness = 0.85;          ///< α: probability of a uniform pick instead of sampling
  double eta = 0.5;                  ///< base learning rate η
  double eta_AH_factor = 1.0;        ///< extra factor on η_AH (the original used 5)
  double negReinforcement = -0.1;    ///< rs_neg, reward of a failed grasp
  double reach_fail_factor = 10.0;   ///< reach-1 failure reward = factor · rs_neg (to A→H only)
  double costThreshold = 0.75;       ///< success when E < costThreshold
  double reward_base = 1.5;          ///< reward of a stable grasp: rs = reward_base − E (§4.10)
  std::string sampler = "categorical";  ///< "categorical" or "firing" (§5.3)
  std::int64_t firing_max_tries = 5;    ///< "firing" sampler: rounds before a uniform pick
  /// "fan_out" (each pre-synaptic unit's weights onto a layer L2-normalized: 1/sqrt(post)) or
  /// "fan_in" (each post-synaptic unit's incoming weights: 1/sqrt(pre)); MODEL.md §5.4
  std::string initial_weights = "fan_out";
  bool use_VR = true;                ///< V→R connection on (§5.2)
  bool auto_hand_orientation = false;  ///< SE1a: no R layer, Appendix 2 palm orientation
  double rot_gaussian_var = 0.75;    ///< GVAR of R's Gaussian-ball output code (grid steps²)
  std::string Reach2Target = "INDEX0";  ///< {INDEX,MIDDLE,THUMB}×{0,1,2}: end effector of reach 2
  std::int64_t snapshot_every = 100;    ///< weight snapshot (and test) every N attempts
  std::int64_t curve_block = 100;       ///< attempts per learning-curve block
  std::int64_t test_attempts = 100;     ///< attempts of each test-mode evaluation (α = 0, no learning)
  /// Conditions test mode evaluates: "training" (the learning conditions), "offgrid" (never
  /// trained: between and just outside the condition grid's nodes, layers.hpp) or "both";
  /// test_attempts trials for each of the two sets evaluated.
  std::string test_conditions = "training";
  /// The original's repeated re-enclosure of touched grasps (docs/MODEL.md §7): after a grasp
  /// whose approach touched the object, the hand closes again from where it stopped, the grasp
  /// is evaluated again (a new force search) and every connection learns again with that
  /// reward, re_enclose_repeats times; the attempt counts once. Reason for true
  /// (docs/EXPERIMENTS.md, "SE3"): the original simulator, whose runs the paper reports, stays
  /// in its grasp phase after a touched grasp until its grasp counter is 1 mod 30
  /// (Object3d.java:2443-2447), so it reinforces every touched grasp about 30 times (29.0
  /// repeats per touched trial, measured); without that, SE3b's tilt-specific circuit learns
  /// from too little (SE3b below SE3a at the paper's length, above it at 10 times the length).
  /// false: one reinforcement per attempt, as the paper's simulation loop reads (Appendix 1).
  bool re_enclose = true;
  std::int64_t re_enclose_repeats = 29;  ///< extra evaluations of a touched grasp (re_enclose)
  bool record_attempts = false;         ///< keep the per-attempt table
  std::int64_t posture_samples = 16;    ///< final postures of successful grasps kept for pictures
  std::int64_t fail_at_attempt = -1;    ///< test-only fault switch: throw RunError at this attempt

  // ---- layers (MODEL.md §5.1) ---------------------------------------------------------------
  std::int64_t hand_locMER_code_len = 7;
  std::int64_t hand_locPAR_code_len = 7;
  std::int64_t hand_locRAD_code_len = 1;
  std::int64_t hand_rotBANK_code_len = 9;
  std::int64_t hand_rotPITCH_code_len = 9;
  std::int64_t hand_rotHEADING_code_len = 1;
  std::int64_t virtual_finger_code_len = 10;
  std::array<double, 2> hand_locMER_range_deg{-30.0, 90.0};
  std::array<double, 2> hand_locPAR_range_deg{-60.0, 60.0};
  std::array<double, 2> hand_locRAD_range{100.0, 400.0};
  double hand_locRAD_single = 400.0;  ///< via-point radius (mu) when there is one RAD unit
  std::array<double, 2> hand_rotBANK_range_deg{10.0, -180.0};
  std::array<double, 2> hand_rotPITCH_range_deg{-90.0, 90.0};
  std::array<double, 2> hand_rotHEADING_range_deg{-45.0, 45.0};

  // ---- input condition and affordance (MODEL.md §3, §5.1, §6) -------------------------------
  std::string condition = "none";       ///< what varies between conditions: none, tilt, location
  bool affordance_sees_condition = false;  ///< A encodes the condition (SE3b, SE4) or existence only
  std::int64_t tilt_code_len = 10;
  double minTILT = 0.0;                 ///< degrees
  double maxTILT = 90.0;                ///< degrees
  std::int64_t obj_locMER_code_len = 10;
  std::int64_t obj_locPAR_code_len = 10;
  std::int64_t obj_locRAD_code_len = 1;
  std::array<double, 2> obj_locMER_range_deg{-45.0, 45.0};
  std::array<double, 2> obj_locPAR_range_deg{-45.0, 45.0};
  std::array<double, 2> obj_locRAD_range{700.0, 1300.0};
  double obj_encode_var = 1.0;          ///< SE4: variance (grid steps²) of A's Gaussian bump

  // ---- objects (MODEL.md §3) -----------------------------------------------------------------
  std::string object = "sphere";        ///< sphere, cylinder, coin, plate, cube
  double sphere_radius = 110.0;
  double cylinder_radius = 100.0;
  double cylinder_length = 700.0;
  double coin_radius = 100.0;
  double coin_thickness = 50.0;
  std::array<double, 3> plate_size{150.0, 150.0, 30.0};
  double cube_side = 66.0;
  double object_azimuth_deg = 0.0;      ///< default object centre, from the shoulder
  double object_elevation_deg = -20.0;
  double object_distance = 1300.0;      ///< mu
  double object_tilt_deg = 0.0;         ///< tilt when the condition is not "tilt"

  // ---- arm and hand (MODEL.md §2) ------------------------------------------------------------
  double upper_arm_length = 800.0;
  double forearm_length = 700.0;
  std::array<double, 2> knuckle_index_rd{67.0, 156.0};
  std::array<double, 2> knuckle_middle_rd{0.0, 159.0};
  std::array<double, 2> knuckle_ring_rd{-45.0, 152.0};
  std::array<double, 2> knuckle_little_rd{-83.0, 144.0};
  std::array<double, 2> phalanges_index{88.0, 77.0};
  std::array<double, 2> phalanges_middle{108.0, 90.0};
  std::array<double, 2> phalanges_ring{94.0, 84.0};
  std::array<double, 2> phalanges_little{55.0, 63.0};
  std::array<double, 2> thumb_base_rd{35.0, 10.0};
  std::array<double, 3> phalanges_thumb{98.0, 90.0, 50.0};
  double phalanx_radius = 16.0;
  double palm_thickness = 30.0;
  std::array<double, 2> shoulder_flex_limits_deg{-180.0, 180.0};
  std::array<double, 2> shoulder_abd_limits_deg{-20.0, 90.0};
  std::array<double, 2> shoulder_rot_limits_deg{-90.0, 90.0};
  std::array<double, 2> elbow_limits_deg{10.0, 180.0};
  std::array<double, 2> wrist_pitch_limits_deg{-90.0, 90.0};
  std::array<double, 2> wrist_heading_limits_deg{-20.0, 80.0};
  std::array<double, 2> wrist_bank_limits_deg{-180.0, 80.0};
  std::array<double, 2> finger_limits_deg{0.0, 108.0};
  std::array<double, 2> thumb_cmc_flex_limits_deg{0.0, 90.0};
  std::array<double, 2> thumb_cmc_abd_limits_deg{0.0, 39.0};
  std::array<double, 2> thumb_mcp_limits_deg{0.0, 90.0};
  std::array<double, 4> start_arm_deg{0.0, 0.0, 0.0, 90.0};  ///< shoulder flex, abd, rot; elbow
  std::array<double, 3> start_wrist_deg{0.0, 0.0, 0.0};      ///< pitch, heading, bank

  // ---- reach (MODEL.md §4.3–4.6, Appendix 2) -------------------------------------------------
  std::string ik_method = "jacobian_transpose";  ///< or "dls" (damped least squares)
  double ik_gain = 5e-7;            ///< Jacobian-transpose gain, rad per mu²
  double ik_max_step = 0.1;         ///< per-joint step clamp, rad
  double ik_tolerance = 3.0;        ///< success distance, mu
  std::int64_t reach1_max_iter = 250;
  std::int64_t reach2_max_iter = 80;
  double ik_dls_damping = 50.0;     ///< DLS damping λ, mu
  std::int64_t backoff_steps = 8;   ///< blended steps of the back-off to the last free pose
  /// When the hand is inside the object at the via point (wrist set) — MODEL.md is silent:
  /// "retreat": move the wrist outward, away from the object centre, in steps of
  /// via_retreat_step until the hand is free, then approach as usual (kHandInObject only if
  /// that fails within via_retreat_max); "fail": end the attempt with kHandInObject. Reason for
  /// "retreat" (docs/EXPERIMENTS.md): the H radii 100..400 put the wrist so near the objects
  /// that in SE1a 35 % and in SE3 53 % of attempts start inside; failing them all leaves SE3 no
  /// room to learn, while enclosing from inside (the engine before) counted fingers closed
  /// inside the object as grasps.
  std::string via_inside = "retreat";
  double via_retreat_step = 25.0;   ///< mu per retreat step
  double via_retreat_max = 600.0;   ///< mu: retreat at most this far beyond the via point

  // ---- enclosure (MODEL.md §4.7) -------------------------------------------------------------
  std::array<double, 3> enclose_rates_thumb{1.0, 0.34, 0.30};  ///< CMC flex, CMC abd, MCP
  std::array<double, 2> enclose_rates_index{0.82, 0.22};       ///< MCP, distal
  std::array<double, 2> enclose_rates_other{0.74, 0.19};       ///< middle, ring, little
  double enclose_step = 0.15;        ///< rad per unit rate per step
  std::int64_t enclose_max_steps = 40;
  std::string enclosure_mode = "preshape";  ///< "preshape": v closes fingers during approach; "none"
  double preshape_gain = 0.1;        ///< pre-contact closing per approach step at v = 1, in enclose steps

  // ---- contacts and stability (MODEL.md §4.8–4.10) -------------------------------------------
  double contact_tolerance = 1.0;    ///< mu: a segment within this distance touches
  double palmThreshold = 125.0;      ///< mu
  /// The palm as a virtual finger (docs/MODEL.md §4.8). "push", the paper's text ("the
  /// movement of the object due to finger contact is towards the palm"): only when the fingers'
  /// net normal force pushes the object toward the palm, the palm pushing back along its
  /// normal. "counteract": within palmThreshold the palm's force is along its normal against the
  /// fingers' net push, whichever way that points ("to counteract the force exerted by the
  /// fingers", the paper); where the fingers push toward the palm this is "push" unchanged.
  /// "geometric": the original simulator's rule (Hand.java:275-292): by distance alone (the
  /// point where the line through the object centre along the palm normal leaves the object
  /// toward the palm, within palmThreshold of the palm centre), the palm pushing away from
  /// itself (with palm_min_force = 1, the original's whole rule).
  /// Reason for "counteract" (docs/MODEL.md §8, docs/EXPERIMENTS.md "The palm"): in this hand no
  /// phalanx reaches past the equator of the 110-mu sphere or the 100-mu rod, and the thumb
  /// opposes the fingers' pads, so the fingers press the object away from the palm (98 % of
  /// evaluated random SE1a grasps, `ilgm babble --preset SE1a`). Under "push" the palm joins
  /// 0.1 % of them and under "geometric" it adds a push nothing balances: neither lets SE1b or
  /// SE3 learn the power grasps the paper reports. Its cost is SE2: on the thin coin it makes
  /// whole-hand grasps more reliable than pinches, and the paper's precision grips do not emerge.
  std::string palm_rule = "counteract";
  /// The palm's force magnitude is >= this (MODEL.md §4.8: free, 0). The original simulator
  /// bounds every contact's magnitude below by 1, the palm's too (ContactList.java:146-156),
  /// and its palm force stays at exactly 1 in 94-99.5 % of the grasps with a palm contact
  /// (measured: docs/EXPERIMENTS.md, "The original simulator").
  double palm_min_force = 0.0;
  double torque_scale = 100.0;
  double slipCost = 0.1;
  double friction_coeff = 1.0;
  std::string force_search = "stochastic";  ///< or "deterministic"
  std::int64_t newton_MAX_IT = 1000;
  double force_search_target = 0.5;  ///< stochastic search stops at E <= this
  std::array<double, 2> force_init_range{1.0, 2.0};
  std::array<double, 2> force_perturb_range{0.01, 0.11};
};

// ---- the key registry --------------------------------------------------------------------------

enum class ValueType { Bool, Int, Real, String, RealList };

/// A value as a user writes it.
using Value = std::variant<bool, std::int64_t, double, std::string, std::vector<double>>;

struct KeySpec {
  std::string name;
  std::string group;    ///< "session", "layers", "condition", "object", "arm", "reach", ...
  ValueType type;
  std::string unit;     ///< "mu", "deg", "rad", "" ...
  std::string meaning;
  double min = 0.0;     ///< inclusive range of an Int, a Real, or every element of a RealList
  double max = 0.0;
  std::size_t list_length = 0;       ///< RealList only
  std::vector<std::string> choices;  ///< String only: the allowed values
  std::function<Value(const Config&)> get;
  std::function<void(Config&, const Value&)> set;  ///< value already checked
};

/// Every key, in the order of the Config structure.
const std::vector<KeySpec>& config_keys();
/// The key of that exact name, or nullptr.
const KeySpec* find_key(std::string_view name);
/// The valid key nearest to `name` (edit distance, case-insensitive), for "did you mean".
std::string nearest_key(std::string_view name);

/// Checks type and range of `value` for `key` and stores it. Integers are accepted for Real
/// keys. Throws InputError naming `where` (file, line, key) on an unknown key, a wrong type or
/// an out-of-range value.
void set_value(Config& config, std::string_view key, const Value& value, SourceLocation where);
Value get_value(const Config& config, std::string_view key);

/// Parses the text of `--set KEY=VALUE` for that key's type ("0.5", "true", "SE", "[1, 2]").
Value parse_value_text(const KeySpec& spec, std::string_view text, const SourceLocation& where);
/// A value as it would be written in a sweep file.
std::string format_value(const Value& value);
std::string type_name(ValueType type);

/// The value named by `text`, the Config field of string key `key`, among `choices` (name,
/// value). Otherwise InputError naming the key and listing the names. The key registry already
/// rejects other texts where a Config is read from a file or --set; this guards the model
/// builders against a Config made in code.
template <class T>
T config_choice(std::string_view key, const std::string& text,
                std::initializer_list<std::pair<std::string_view, T>> choices) {
  std::string names;
  for (const auto& [name, value] : choices) {
    if (text == name) return value;
    names += (names.empty() ? "" : ", ") + std::string(name);
  }
  throw InputError(SourceLocation{"", 0, std::string(key)},
                   "unknown " + std::string(key) + " '" + text + "' (" + names + ")");
}

/// Weight snapshots (each with its test) a learner of `config` makes: at attempt 0, every
/// snapshot_every attempts and at the end (learn::Learner::run; its test pins this count).
std::int64_t snapshot_count(const Config& config);

/// Cross-key checks a single value cannot make (e.g. snapshot_every <= MAXBABBLE). Throws
/// InputError whose location is `where` with the offending key filled in.
void validate(const Config& config, SourceLocation where = {});

/// The canonical JSON text of a configuration: every key, sorted, exact doubles. Equal configs
/// give equal text, so its hash identifies the configuration.
std::string canonical_json(const Config& config);
/// Reads a configuration back from canonical_json() output (keys missing keep their defaults).
Config config_from_json(std::string_view json, const SourceLocation& where);

// ---- the paper's experiments (MODEL.md §6, paper Appendix 3) ------------------------------------

/// Names of the presets: SE1a, SE1b, SE2, SE3a, SE3b, SE4.
const std::vector<std::string>& preset_names();
/// The configuration of a preset; throws InputError (with suggestion) for an unknown name.
Config preset(std::string_view name);
/// One-line description of what the preset shows.
std::string preset_description(std::string_view name);

}  // namespace ilgm
