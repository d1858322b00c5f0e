// ilgm/core/config_keys.inc — every configuration key, defined once.
//
// Each entry is one key of Config: its name (the Config field and the key users write), default,
// range, unit, group, role and meaning. The includer defines the five macros; config.hpp makes
// the Config fields of them and config.cpp the key registry (sweep files, --set, `ilgm presets`,
// the JSON stored in run files, the run identity). A key cannot be in one and not the other.
//
//   ILGM_INT(name, default, min, max, group, role, meaning)            std::int64_t
//   ILGM_REAL(name, default, min, max, unit, group, role, meaning)     double
//   ILGM_BOOL(name, default, group, role, meaning)                     bool
//   ILGM_STRING(name, default, (choices...), group, role, meaning)     std::string
//   ILGM_LIST(name, length, (default...), min, max, unit, group, role, meaning)
//                                                           std::array<double, length>
//
// Ranges are inclusive (for a list, of every element). Values are in the units a user writes:
// lengths in model units (mu), angles in degrees (names end in _deg; the simulation converts to
// radians once, when it builds its model). Keys use the paper's own names where the paper has
// one (Randomness, negReinforcement, hand_rotBANK_code_len, MAXBABBLE, ...).
//
// role: Science keys define what a learner does and so its identity (configuration hash, run
// key, seed: docs/SWEEPS.md "Run identity"). RunOption keys choose what is recorded and
// measured, how often, and test switches; a learner's babbling and weights do not depend on
// them (tests/core/config_test.cpp and tests/learn/session_test.cpp check it), so they are left
// out of its identity and cannot be sweep axes.

// ---- session -------------------------------------------------------------------------
ILGM_INT(MAXBABBLE, 1000, 1, 1e9, "session", Science,
         "attempts in a learning session")
ILGM_INT(MAXROTATE, 1, 1, 1e6, "session", Science,
         "wrist-rotation trials per approach (paper's N/A = 1)")
ILGM_INT(MAXREACH, 1, 1, 1e9, "session", Science,
         "approaches per input condition (paper's N/A = 1)")
ILGM_REAL(Randomness, 0.85, 0, 1, "", "session", Science,
          "alpha: probability of a uniform pick instead of sampling the learned distribution")
ILGM_REAL(eta, 0.5, 0, 1e3, "", "session", Science,
          "base learning rate: eta_AR = eta_VR = eta_HR = eta, eta_AV = eta_AH = eta/MAXROTATE")
ILGM_REAL(eta_AH_factor, 1.0, 0, 1e3, "", "session", Science,
          "extra factor on eta_AH (the original simulator used 5)")
ILGM_REAL(negReinforcement, -0.1, -10, 0, "", "session", Science,
          "rs_neg: reward of a failed grasp")
ILGM_REAL(reach_fail_factor, 10.0, 0, 1e3, "", "session", Science,
          "reach-1 failure gives factor*rs_neg to A->H only")
ILGM_REAL(costThreshold, 0.75, 0, 1e3, "", "session", Science,
          "E threshold: a grasp succeeds when E < costThreshold; reward reward_base - E")
ILGM_REAL(reward_base, 1.5, -1e6, 1e6, "", "session", Science,
          "reward of a stable grasp is reward_base - E (MODEL.md 4.10: 1.5)")
ILGM_STRING(sampler, "categorical", ("categorical", "firing"), "session", Science,
            "how a unit is drawn from a layer's distribution")
// MODEL.md §5.4 says "every row uniform and L2-normalized". Read as each post-synaptic unit's
// incoming row ("fan_in"), every A->H/V weight is 1 (A has one unit in SE1/SE2): normalization
// does nothing, a success's 0.5*(1.5-E) is lost among 1000 H units of weight 1, and SE1a needs
// ~10000 attempts to rise from 11% to 62%. Read as the row a one-hot input unit projects onto
// the layer ("fan_out", as stored pre x post, the default), the initial drive W a is a unit
// vector and SE1a learns within its 1000 attempts as the paper reports.
ILGM_STRING(initial_weights, "fan_out", ("fan_out", "fan_in"), "session", Science,
            "initial weight rows, uniform and L2-normalized over: fan_out = each pre-synaptic unit's weights onto the layer (1/sqrt(post units)); fan_in = each post-synaptic unit's inputs (1/sqrt(pre units))")
ILGM_INT(firing_max_tries, 5, 1, 1000, "session", Science,
         "'firing' sampler: rounds before a uniform pick")
ILGM_BOOL(use_VR, true, "session", Science,
          "V->R connection conditions the wrist rotation")
ILGM_BOOL(auto_hand_orientation, false, "session", Science,
          "no R layer: automatic palm orientation during the approach (SE1a)")
ILGM_REAL(rot_gaussian_var, 0.75, 1e-6, 1e6, "grid steps^2", "session", Science,
          "GVAR of R's Gaussian-ball output code")
ILGM_STRING(Reach2Target, "INDEX0", ("INDEX0", "INDEX1", "INDEX2", "MIDDLE0", "MIDDLE1", "MIDDLE2", "THUMB0", "THUMB1", "THUMB2"), "session", Science,
            "hand point driven to the object in reach 2 (0 knuckle, 1 middle joint, 2 tip)")
ILGM_INT(snapshot_every, 100, 1, 1e9, "session", RunOption,
         "weight snapshot and test-mode evaluation every N attempts (and at the end)")
ILGM_INT(curve_block, 100, 1, 1e9, "session", RunOption,
         "attempts per learning-curve block")
ILGM_INT(test_attempts, 100, 1, 1e7, "session", RunOption,
         "attempts per test-mode evaluation (alpha = 0, learning off)")
// Conditions test mode evaluates: "training" (the learning conditions), "offgrid" (never
// trained: between and just outside the condition grid's nodes, layers.hpp) or "both";
// test_attempts trials for each of the two sets evaluated.
ILGM_STRING(test_conditions, "training", ("training", "offgrid", "both"), "session", RunOption,
            "conditions of each test-mode evaluation: training (the learning conditions), offgrid (between and just outside the condition grid's nodes, never trained) or both; test_attempts trials per set")
// The original's repeated re-enclosure of touched grasps (docs/MODEL.md §7): after a grasp
// whose approach touched the object, the hand closes again from where it stopped, the grasp
// is evaluated again (a new force search) and every connection learns again with that
// reward, re_enclose_repeats times; the attempt counts once. Reason for true
// (docs/EXPERIMENTS.md, "SE3"): the original simulator, whose runs the paper reports, stays
// in its grasp phase after a touched grasp until its grasp counter is 1 mod 30
// (Object3d.java:2443-2447), so it reinforces every touched grasp about 30 times (29.0
// repeats per touched trial, measured); without that, SE3b's tilt-specific circuit learns
// from too little (SE3b below SE3a at the paper's length, above it at 10 times the length).
// false: one reinforcement per attempt, as the paper's simulation loop reads (Appendix 1).
ILGM_BOOL(re_enclose, true, "session", Science,
          "the original's repeated re-enclosure: a touched grasp is closed again, evaluated again and learned from again re_enclose_repeats times")
ILGM_INT(re_enclose_repeats, 29, 1, 1000, "session", Science,
         "extra evaluations and reinforcements of a touched grasp when re_enclose (the original: about 29)")
ILGM_BOOL(record_attempts, false, "output", RunOption,
          "keep the per-attempt table")
ILGM_INT(posture_samples, 16, 0, 1e6, "output", RunOption,
         "final hand postures of successful grasps kept for pictures")
ILGM_INT(fail_at_attempt, -1, -1, 1e9, "testing", RunOption,
         "fault switch for tests: the run fails at this attempt (-1 off)")

// ---- layers --------------------------------------------------------------------------
ILGM_INT(hand_locMER_code_len, 7, 1, 1000, "layers", Science,
         "H layer units along azimuth")
ILGM_INT(hand_locPAR_code_len, 7, 1, 1000, "layers", Science,
         "H layer units along elevation")
ILGM_INT(hand_locRAD_code_len, 1, 1, 1000, "layers", Science,
         "H layer units along radius")
ILGM_INT(hand_rotBANK_code_len, 9, 1, 1000, "layers", Science,
         "R layer units along bank (pronation/supination)")
ILGM_INT(hand_rotPITCH_code_len, 9, 1, 1000, "layers", Science,
         "R layer units along pitch (extension/flexion)")
ILGM_INT(hand_rotHEADING_code_len, 1, 1, 1000, "layers", Science,
         "R layer units along heading (radial/ulnar deviation)")
ILGM_INT(virtual_finger_code_len, 10, 1, 1000, "layers", Science,
         "V layer units (v from 0 to 1)")
ILGM_LIST(hand_locMER_range_deg, 2, (-30.0, 90.0), -360, 360, "deg", "layers", Science,
          "azimuth range of H's preferred values")
ILGM_LIST(hand_locPAR_range_deg, 2, (-60.0, 60.0), -90, 90, "deg", "layers", Science,
          "elevation range of H's preferred values")
ILGM_LIST(hand_locRAD_range, 2, (100.0, 400.0), 0, 1e5, "mu", "layers", Science,
          "radius range of H's preferred values")
ILGM_REAL(hand_locRAD_single, 400.0, 0, 1e5, "mu", "layers", Science,
          "via-point radius when H has one RAD unit")
ILGM_LIST(hand_rotBANK_range_deg, 2, (10.0, -180.0), -360, 360, "deg", "layers", Science,
          "bank range of R's preferred values")
ILGM_LIST(hand_rotPITCH_range_deg, 2, (-90.0, 90.0), -360, 360, "deg", "layers", Science,
          "pitch range of R's preferred values")
ILGM_LIST(hand_rotHEADING_range_deg, 2, (-45.0, 45.0), -360, 360, "deg", "layers", Science,
          "heading range of R's preferred values (one unit -> 0)")

// ---- condition -----------------------------------------------------------------------
ILGM_STRING(condition, "none", ("none", "tilt", "location"), "condition", Science,
            "what changes between input conditions")
ILGM_BOOL(affordance_sees_condition, false, "condition", Science,
          "A encodes the condition (SE3b, SE4); false: existence only")
ILGM_INT(tilt_code_len, 10, 1, 1000, "condition", Science,
         "tilt units (conditions) between minTILT and maxTILT")
ILGM_REAL(minTILT, 0.0, -180, 180, "deg", "condition", Science,
          "smallest object tilt about the forward axis")
ILGM_REAL(maxTILT, 90.0, -180, 180, "deg", "condition", Science,
          "largest object tilt about the forward axis")
ILGM_INT(obj_locMER_code_len, 10, 1, 1000, "condition", Science,
         "object-location units along azimuth (SE4)")
ILGM_INT(obj_locPAR_code_len, 10, 1, 1000, "condition", Science,
         "object-location units along elevation (SE4)")
ILGM_INT(obj_locRAD_code_len, 1, 1, 1000, "condition", Science,
         "object-location units along radius (SE4)")
ILGM_LIST(obj_locMER_range_deg, 2, (-45.0, 45.0), -180, 180, "deg", "condition", Science,
          "object azimuth range (SE4)")
ILGM_LIST(obj_locPAR_range_deg, 2, (-45.0, 45.0), -90, 90, "deg", "condition", Science,
          "object elevation range (SE4)")
ILGM_LIST(obj_locRAD_range, 2, (700.0, 1300.0), 0, 1e5, "mu", "condition", Science,
          "object distance range (SE4)")
ILGM_REAL(obj_encode_var, 1.0, 0, 1e6, "grid steps^2", "condition", Science,
          "variance of A's Gaussian location bump (SE4)")

// ---- object --------------------------------------------------------------------------
ILGM_STRING(object, "sphere", ("sphere", "cylinder", "coin", "plate", "cube"), "object", Science,
            "the object to grasp")
ILGM_REAL(sphere_radius, 110.0, 1e-3, 1e5, "mu", "object", Science,
          "sphere radius")
ILGM_REAL(cylinder_radius, 100.0, 1e-3, 1e5, "mu", "object", Science,
          "cylinder (rod) radius")
ILGM_REAL(cylinder_length, 700.0, 1e-3, 1e5, "mu", "object", Science,
          "cylinder length (axis left-right at tilt 0)")
ILGM_REAL(coin_radius, 100.0, 1e-3, 1e5, "mu", "object", Science,
          "coin radius")
ILGM_REAL(coin_thickness, 50.0, 1e-3, 1e5, "mu", "object", Science,
          "coin thickness")
ILGM_LIST(plate_size, 3, (150.0, 150.0, 30.0), 1e-3, 1e5, "mu", "object", Science,
          "plate box sides (forward, left, up)")
ILGM_REAL(cube_side, 66.0, 1e-3, 1e5, "mu", "object", Science,
          "cube side")
ILGM_REAL(object_azimuth_deg, 0.0, -180, 180, "deg", "object", Science,
          "object centre azimuth from the shoulder")
ILGM_REAL(object_elevation_deg, -20.0, -90, 90, "deg", "object", Science,
          "object centre elevation from the shoulder")
ILGM_REAL(object_distance, 1300.0, 0, 1e5, "mu", "object", Science,
          "object centre distance from the shoulder")
ILGM_REAL(object_tilt_deg, 0.0, -180, 180, "deg", "object", Science,
          "object tilt about the forward axis when the condition is not tilt")

// ---- arm and hand --------------------------------------------------------------------
ILGM_REAL(upper_arm_length, 800.0, 1e-3, 1e5, "mu", "arm", Science,
          "shoulder to elbow")
ILGM_REAL(forearm_length, 700.0, 1e-3, 1e5, "mu", "arm", Science,
          "elbow to wrist")
ILGM_LIST(knuckle_index_rd, 2, (67.0, 156.0), -1e4, 1e4, "mu", "arm", Science,
          "index MCP (radial, distal) from the wrist")
ILGM_LIST(knuckle_middle_rd, 2, (0.0, 159.0), -1e4, 1e4, "mu", "arm", Science,
          "middle MCP (radial, distal) from the wrist")
ILGM_LIST(knuckle_ring_rd, 2, (-45.0, 152.0), -1e4, 1e4, "mu", "arm", Science,
          "ring MCP (radial, distal) from the wrist")
ILGM_LIST(knuckle_little_rd, 2, (-83.0, 144.0), -1e4, 1e4, "mu", "arm", Science,
          "little MCP (radial, distal) from the wrist")
ILGM_LIST(phalanges_index, 2, (88.0, 77.0), 1e-3, 1e4, "mu", "arm", Science,
          "index proximal, distal phalanx lengths")
ILGM_LIST(phalanges_middle, 2, (108.0, 90.0), 1e-3, 1e4, "mu", "arm", Science,
          "middle proximal, distal phalanx lengths")
ILGM_LIST(phalanges_ring, 2, (94.0, 84.0), 1e-3, 1e4, "mu", "arm", Science,
          "ring proximal, distal phalanx lengths")
ILGM_LIST(phalanges_little, 2, (55.0, 63.0), 1e-3, 1e4, "mu", "arm", Science,
          "little proximal, distal phalanx lengths")
ILGM_LIST(thumb_base_rd, 2, (35.0, 10.0), -1e4, 1e4, "mu", "arm", Science,
          "thumb CMC (radial, distal) from the wrist")
ILGM_LIST(phalanges_thumb, 3, (98.0, 90.0, 50.0), 1e-3, 1e4, "mu", "arm", Science,
          "thumb metacarpal, proximal, distal lengths")
ILGM_REAL(phalanx_radius, 16.0, 1e-3, 1e4, "mu", "arm", Science,
          "capsule radius of every phalanx")
ILGM_REAL(palm_thickness, 30.0, 1e-3, 1e4, "mu", "arm", Science,
          "thickness of the palm slab")
ILGM_LIST(shoulder_flex_limits_deg, 2, (-180.0, 180.0), -360, 360, "deg", "arm", Science,
          "shoulder flexion/extension limits")
ILGM_LIST(shoulder_abd_limits_deg, 2, (-20.0, 90.0), -360, 360, "deg", "arm", Science,
          "shoulder abduction/adduction limits")
ILGM_LIST(shoulder_rot_limits_deg, 2, (-90.0, 90.0), -360, 360, "deg", "arm", Science,
          "humeral rotation limits")
ILGM_LIST(elbow_limits_deg, 2, (10.0, 180.0), -360, 360, "deg", "arm", Science,
          "elbow flexion limits (0 = straight)")
ILGM_LIST(wrist_pitch_limits_deg, 2, (-90.0, 90.0), -360, 360, "deg", "arm", Science,
          "wrist extension/flexion limits")
ILGM_LIST(wrist_heading_limits_deg, 2, (-20.0, 80.0), -360, 360, "deg", "arm", Science,
          "wrist radial/ulnar deviation limits")
ILGM_LIST(wrist_bank_limits_deg, 2, (-180.0, 80.0), -360, 360, "deg", "arm", Science,
          "pronation/supination limits")
ILGM_LIST(finger_limits_deg, 2, (0.0, 108.0), -360, 360, "deg", "arm", Science,
          "MCP and distal limits of index, middle, ring, little")
ILGM_LIST(thumb_cmc_flex_limits_deg, 2, (0.0, 90.0), -360, 360, "deg", "arm", Science,
          "thumb CMC flexion limits")
ILGM_LIST(thumb_cmc_abd_limits_deg, 2, (0.0, 39.0), -360, 360, "deg", "arm", Science,
          "thumb CMC abduction limits")
ILGM_LIST(thumb_mcp_limits_deg, 2, (0.0, 90.0), -360, 360, "deg", "arm", Science,
          "thumb MCP limits (IP coupled)")
ILGM_LIST(start_arm_deg, 4, (0.0, 0.0, 0.0, 90.0), -360, 360, "deg", "arm", Science,
          "start posture: shoulder flex, abd, rot, elbow")
ILGM_LIST(start_wrist_deg, 3, (0.0, 0.0, 0.0), -360, 360, "deg", "arm", Science,
          "start posture: wrist pitch, heading, bank")

// ---- reach ---------------------------------------------------------------------------
ILGM_STRING(ik_method, "jacobian_transpose", ("jacobian_transpose", "dls"), "reach", Science,
            "inverse-kinematics update rule")
ILGM_REAL(ik_gain, 5e-7, 0, 1, "rad/mu^2", "reach", Science,
          "Jacobian-transpose gain")
ILGM_REAL(ik_max_step, 0.1, 1e-6, 3.15, "rad", "reach", Science,
          "per-joint step clamp")
ILGM_REAL(ik_tolerance, 3.0, 1e-6, 1e4, "mu", "reach", Science,
          "reach success distance")
ILGM_INT(reach1_max_iter, 250, 1, 1e6, "reach", Science,
         "IK iterations of reach 1 (to the via point)")
ILGM_INT(reach2_max_iter, 80, 1, 1e6, "reach", Science,
         "IK iterations of reach 2 (the approach)")
ILGM_REAL(ik_dls_damping, 50.0, 0, 1e6, "mu", "reach", Science,
          "damped-least-squares damping lambda")
ILGM_INT(backoff_steps, 8, 1, 1000, "reach", Science,
         "blended steps of the back-off to the last contact-free pose")
// When the hand is inside the object at the via point (wrist set) — MODEL.md is silent:
// "retreat": move the wrist outward, away from the object centre, in steps of
// via_retreat_step until the hand is free, then approach as usual (kHandInObject only if
// that fails within via_retreat_max); "fail": end the attempt with kHandInObject. Reason for
// "retreat" (docs/EXPERIMENTS.md): the H radii 100..400 put the wrist so near the objects
// that in SE1a 35 % and in SE3 53 % of attempts start inside; failing them all leaves SE3 no
// room to learn, while enclosing from inside would count fingers closed inside the object as
// grasps.
ILGM_STRING(via_inside, "retreat", ("retreat", "fail"), "reach", Science,
            "hand inside the object at the via point: retreat outward until free, or fail (hand_in_object)")
ILGM_REAL(via_retreat_step, 25.0, 1e-3, 1e5, "mu", "reach", Science,
          "wrist step of the retreat from inside the object")
ILGM_REAL(via_retreat_max, 600.0, 0, 1e6, "mu", "reach", Science,
          "farthest retreat beyond the via point before hand_in_object")

// ---- enclosure -----------------------------------------------------------------------
ILGM_LIST(enclose_rates_thumb, 3, (1.0, 0.34, 0.30), 0, 100, "", "enclosure", Science,
          "closing rates: thumb CMC flex, CMC abd, MCP")
ILGM_LIST(enclose_rates_index, 2, (0.82, 0.22), 0, 100, "", "enclosure", Science,
          "closing rates: index MCP, distal")
ILGM_LIST(enclose_rates_other, 2, (0.74, 0.19), 0, 100, "", "enclosure", Science,
          "closing rates: middle, ring, little MCP, distal")
ILGM_REAL(enclose_step, 0.15, 1e-6, 3.15, "rad", "enclosure", Science,
          "closing step factor")
ILGM_INT(enclose_max_steps, 40, 1, 1e5, "enclosure", Science,
         "closing steps at most")
ILGM_STRING(enclosure_mode, "preshape", ("preshape", "none"), "enclosure", Science,
            "preshape: v closes the fingers during the approach; none: v unused")
ILGM_REAL(preshape_gain, 0.1, 0, 100, "", "enclosure", Science,
          "pre-contact closing per approach step at v = 1, in closing steps")

// ---- stability -----------------------------------------------------------------------
ILGM_REAL(contact_tolerance, 1.0, 0, 1e3, "mu", "stability", Science,
          "a segment this close to the object touches it")
ILGM_REAL(palmThreshold, 125.0, 0, 1e5, "mu", "stability", Science,
          "palm acts as a virtual finger within this distance of the object")
// The palm as a virtual finger (docs/MODEL.md §4.8). "push", the paper's text ("the
// movement of the object due to finger contact is towards the palm"): only when the fingers'
// net normal force pushes the object toward the palm, the palm pushing back along its
// normal. "counteract": within palmThreshold the palm's force is along its normal against the
// fingers' net push, whichever way that points ("to counteract the force exerted by the
// fingers", the paper); where the fingers push toward the palm this is "push" unchanged.
// "geometric": the original simulator's rule (Hand.java:275-292): by distance alone (the
// point where the line through the object centre along the palm normal leaves the object
// toward the palm, within palmThreshold of the palm centre), the palm pushing away from
// itself (with palm_min_force = 1, the original's whole rule).
// Reason for "counteract" (docs/MODEL.md §8, docs/EXPERIMENTS.md "The palm"): in this hand no
// phalanx reaches past the equator of the 110-mu sphere or the 100-mu rod, and the thumb
// opposes the fingers' pads, so the fingers press the object away from the palm (98 % of
// evaluated random SE1a grasps, `ilgm babble --preset SE1a`). Under "push" the palm joins
// 0.1 % of them and under "geometric" it adds a push nothing balances: neither lets SE1b or
// SE3 learn the power grasps the paper reports. Its cost is SE2: on the thin coin it makes
// whole-hand grasps more reliable than pinches, and the paper's precision grips do not emerge.
ILGM_STRING(palm_rule, "counteract", ("counteract", "push", "geometric"), "stability", Science,
            "palm as virtual finger: counteract the fingers' net push either way; push back only when they push toward it; or geometric (the original simulator's: within palmThreshold by distance alone, pushing away from the palm)")
// The palm's force magnitude is >= this (MODEL.md §4.8: free, 0). The original simulator
// bounds every contact's magnitude below by 1, the palm's too (ContactList.java:146-156),
// and its palm force stays at exactly 1 in 94-99.5 % of the grasps with a palm contact
// (measured: docs/EXPERIMENTS.md, "The original simulator").
ILGM_REAL(palm_min_force, 0.0, 0, 1e6, "", "stability", Science,
          "lower bound of the palm's force magnitude (0: free; the original simulator: 1)")
ILGM_REAL(torque_scale, 100.0, 1e-6, 1e9, "mu", "stability", Science,
          "net torque is divided by this")
ILGM_REAL(slipCost, 0.1, 0, 1e6, "", "stability", Science,
          "weight of the slip term of E")
ILGM_REAL(friction_coeff, 1.0, 0, 1e3, "", "stability", Science,
          "slip counts where tangential/normal exceeds this")
ILGM_STRING(force_search, "stochastic", ("stochastic", "deterministic"), "stability", Science,
            "minimizer of E over contact force magnitudes")
ILGM_INT(newton_MAX_IT, 1000, 1, 1e8, "stability", Science,
         "iterations of the stochastic force search")
ILGM_REAL(force_search_target, 0.5, 0, 1e6, "", "stability", Science,
          "stochastic search stops at E <= this")
ILGM_LIST(force_init_range, 2, (1.0, 2.0), 1, 1e6, "", "stability", Science,
          "initial force magnitudes drawn from [lo, hi)")
ILGM_LIST(force_perturb_range, 2, (0.01, 0.11), 0, 1e6, "", "stability", Science,
          "perturbation size of one force, drawn from [lo, hi)")
