#include "ilgm/core/config.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace ilgm {
namespace {

/// A valid value of `k` other than `v` (inside the key's range and choices).
Value other_value(const KeySpec& k, const Value& v) {
  auto nudge = [&k](double x) {
    const double step = std::max(1.0, std::abs(x) * 0.25);
    return x + step <= k.max ? x + step : x - step >= k.min ? x - step : (k.min + k.max) / 2;
  };
  switch (k.type) {
    case ValueType::Bool: return !std::get<bool>(v);
    case ValueType::Int: {
      const auto x = std::get<std::int64_t>(v);
      return x + 1 <= static_cast<std::int64_t>(k.max) ? x + 1 : x - 1;
    }
    case ValueType::Real: return nudge(std::get<double>(v));
    case ValueType::String:
      for (const auto& choice : k.choices) {
        if (choice != std::get<std::string>(v)) return choice;
      }
      break;
    case ValueType::RealList: {
      auto list = std::get<std::vector<double>>(v);
      for (double& x : list) x = nudge(x);
      return list;
    }
  }
  ADD_FAILURE() << k.name << " has no second value";
  return v;
}

/// The keys whose values differ between a and b.
std::set<std::string> differing_keys(const Config& a, const Config& b) {
  std::set<std::string> out;
  for (const auto& k : config_keys()) {
    if (k.get(a) != k.get(b)) out.insert(k.name);
  }
  return out;
}

TEST(ConfigKeys, NamesAreUniqueAndEveryKeySetsItsOwnFieldOnly) {
  std::set<std::string> names;
  const Config defaults;
  for (const auto& k : config_keys()) {
    EXPECT_TRUE(names.insert(k.name).second) << "duplicate key " << k.name;
    EXPECT_FALSE(k.meaning.empty()) << k.name;
    Config c;
    const Value v = other_value(k, k.get(defaults));
    ASSERT_NE(v, k.get(defaults)) << k.name;
    set_value(c, k.name, v, {});
    EXPECT_EQ(k.get(c), v) << k.name;
    EXPECT_EQ(get_value(c, k.name), v) << k.name;
    EXPECT_EQ(differing_keys(c, defaults), std::set<std::string>{k.name}) << k.name;
    const Config back = config_from_json(canonical_json(c), {});
    EXPECT_EQ(k.get(back), v) << k.name << " does not survive the canonical JSON";
  }
  EXPECT_GT(names.size(), 100u);
}

// A run's identity is its Science keys: each of them, changed, changes identity_json (none can
// drop out of the run key), and no run option does.
TEST(ConfigKeys, IdentityHoldsEveryScienceKeyAndNoRunOption) {
  const std::set<std::string> run_options{"record_attempts", "posture_samples", "fail_at_attempt",
                                          "snapshot_every",  "curve_block",     "test_attempts",
                                          "test_conditions"};
  std::set<std::string> found;
  for (const auto& name : preset_names()) {
    const Config base = preset(name);
    const std::string identity = identity_json(base);
    for (const auto& k : config_keys()) {
      Config c = base;
      set_value(c, k.name, other_value(k, k.get(base)), {});
      if (k.role == KeyRole::RunOption) {
        found.insert(k.name);
        EXPECT_EQ(identity_json(c), identity) << name << ": run option " << k.name;
        EXPECT_NE(canonical_json(c), canonical_json(base)) << name << " " << k.name;
      } else {
        EXPECT_NE(identity_json(c), identity) << name << ": science key " << k.name;
      }
    }
  }
  EXPECT_EQ(found, run_options);
}

TEST(ConfigKeys, DefaultsAreInsideTheirOwnRangesAndValid) {
  for (const auto& name : preset_names()) {
    const Config c = preset(name);
    for (const auto& k : config_keys()) {
      Config fresh;
      EXPECT_NO_THROW(set_value(fresh, k.name, k.get(c), {})) << name << " " << k.name;
    }
    EXPECT_NO_THROW(validate(c)) << name;
  }
}

TEST(ConfigKeys, UnknownKeyNamesLocationAndSuggestion) {
  Config c;
  try {
    set_value(c, "Randomnes", Value(0.5), SourceLocation{"sweeps/x.toml", 12, ""});
    FAIL() << "no exception";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("sweeps/x.toml:12"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'Randomnes'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("did you mean 'Randomness'"), std::string::npos) << msg;
  }
}

TEST(ConfigKeys, WrongTypeAndOutOfRangeAreRejected) {
  Config c;
  EXPECT_THROW(set_value(c, "Randomness", Value(std::string("high")), {}), InputError);
  EXPECT_THROW(set_value(c, "Randomness", Value(1.5), {}), InputError);
  EXPECT_THROW(set_value(c, "MAXBABBLE", Value(2.5), {}), InputError);
  EXPECT_THROW(set_value(c, "sampler", Value(std::string("greedy")), {}), InputError);
  EXPECT_THROW(set_value(c, "plate_size", Value(std::vector<double>{1, 2}), {}), InputError);
  set_value(c, "Randomness", Value(std::int64_t{1}), {});  // integer accepted for a number
  EXPECT_EQ(c.Randomness, 1.0);
}

TEST(ConfigKeys, ParseValueTextByType) {
  const SourceLocation cli{"", 0, ""};
  EXPECT_EQ(std::get<double>(parse_value_text(*find_key("Randomness"), "0.25", cli)), 0.25);
  EXPECT_EQ(std::get<std::int64_t>(parse_value_text(*find_key("MAXBABBLE"), "600", cli)), 600);
  EXPECT_EQ(std::get<bool>(parse_value_text(*find_key("use_VR"), "false", cli)), false);
  EXPECT_EQ(std::get<std::vector<double>>(parse_value_text(*find_key("plate_size"), "[1, 2,3]", cli)),
            (std::vector<double>{1, 2, 3}));
  EXPECT_THROW(parse_value_text(*find_key("MAXBABBLE"), "6x", cli), InputError);
}

TEST(ConfigJson, CanonicalJsonRoundTripsExactly) {
  for (const auto& name : preset_names()) {
    Config c = preset(name);
    c.ik_gain = 1.0 / 3.0;  // a value with no short decimal form
    const std::string text = canonical_json(c);
    const Config back = config_from_json(text, {});
    EXPECT_EQ(canonical_json(back), text) << name;
    EXPECT_EQ(back.ik_gain, c.ik_gain);
  }
  EXPECT_NE(canonical_json(preset("SE3a")), canonical_json(preset("SE3b")));
}

TEST(Presets, CarryThePaperTables) {
  const Config se1b = preset("SE1b");
  EXPECT_EQ(se1b.hand_rotBANK_code_len, 11);
  EXPECT_EQ(se1b.hand_rotHEADING_code_len, 6);
  EXPECT_EQ(se1b.MAXROTATE, 55);
  EXPECT_EQ(se1b.Randomness, 0.95);
  const Config se2 = preset("SE2");
  EXPECT_EQ(se2.MAXBABBLE, 45000);
  EXPECT_EQ(se2.Reach2Target, "INDEX2");
  EXPECT_EQ(se2.negReinforcement, -0.05);
  EXPECT_EQ(se2.object, "coin");
  const Config se4 = preset("SE4");
  EXPECT_EQ(se4.palmThreshold, 128);
  EXPECT_EQ(se4.condition, "location");
  EXPECT_TRUE(preset("SE1a").auto_hand_orientation);
  EXPECT_FALSE(preset("SE3a").affordance_sees_condition);
  EXPECT_TRUE(preset("SE3b").affordance_sees_condition);
  EXPECT_THROW(preset("SE5"), InputError);
}

TEST(Validate, CrossKeyErrorsNameTheKey) {
  Config c;
  c.snapshot_every = c.MAXBABBLE + 1;
  try {
    validate(c, SourceLocation{"s.toml", 3, ""});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("s.toml:3: key 'snapshot_every'"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace ilgm

// config_choice: the value for a listed name; otherwise an error naming the key and the names.
TEST(ConfigChoice, PicksTheNamedValueOrNamesKeyAndChoices) {
  enum class Kind { kA, kB };
  EXPECT_EQ(ilgm::config_choice<Kind>("k", "b", {{"a", Kind::kA}, {"b", Kind::kB}}), Kind::kB);
  try {
    ilgm::config_choice<Kind>("palm_rule", "pull", {{"counteract", Kind::kA}, {"push", Kind::kB}});
    ADD_FAILURE() << "no error";
  } catch (const ilgm::InputError& e) {
    EXPECT_EQ(e.where().key, "palm_rule");
    const std::string what = e.what();
    EXPECT_NE(what.find("'pull'"), std::string::npos) << what;
    EXPECT_NE(what.find("counteract, push"), std::string::npos) << what;
  }
}
