#include "ilgm/core/config.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ilgm/core/suggest.hpp"

namespace ilgm {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

KeySpec spec(const char* name, const char* group, ValueType type, KeyRole role, const char* unit,
             const char* meaning, double lo, double hi) {
  KeySpec k;
  k.name = name;
  k.group = group;
  k.type = type;
  k.role = role;
  k.unit = unit;
  k.meaning = meaning;
  k.min = lo;
  k.max = hi;
  return k;
}

KeySpec real_key(const char* name, const char* group, KeyRole role, double Config::*field,
                 double lo, double hi, const char* unit, const char* meaning) {
  KeySpec k = spec(name, group, ValueType::Real, role, unit, meaning, lo, hi);
  k.get = [field](const Config& c) { return Value(c.*field); };
  k.set = [field](Config& c, const Value& v) { c.*field = std::get<double>(v); };
  return k;
}

KeySpec int_key(const char* name, const char* group, KeyRole role, std::int64_t Config::*field,
                double lo, double hi, const char* meaning) {
  KeySpec k = spec(name, group, ValueType::Int, role, "", meaning, lo, hi);
  k.get = [field](const Config& c) { return Value(c.*field); };
  k.set = [field](Config& c, const Value& v) { c.*field = std::get<std::int64_t>(v); };
  return k;
}

KeySpec bool_key(const char* name, const char* group, KeyRole role, bool Config::*field,
                 const char* meaning) {
  KeySpec k = spec(name, group, ValueType::Bool, role, "", meaning, 0, 1);
  k.get = [field](const Config& c) { return Value(c.*field); };
  k.set = [field](Config& c, const Value& v) { c.*field = std::get<bool>(v); };
  return k;
}

KeySpec string_key(const char* name, const char* group, KeyRole role, std::string Config::*field,
                   std::vector<std::string> choices, const char* meaning) {
  KeySpec k = spec(name, group, ValueType::String, role, "", meaning, 0, 0);
  k.choices = std::move(choices);
  k.get = [field](const Config& c) { return Value(c.*field); };
  k.set = [field](Config& c, const Value& v) { c.*field = std::get<std::string>(v); };
  return k;
}

template <std::size_t N>
KeySpec list_key(const char* name, const char* group, KeyRole role,
                 std::array<double, N> Config::*field, double lo, double hi, const char* unit,
                 const char* meaning) {
  KeySpec k = spec(name, group, ValueType::RealList, role, unit, meaning, lo, hi);
  k.list_length = N;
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
  std::vector<KeySpec> k;
#define ILGM_INT(name, def, lo, hi, group, role, meaning) \
  k.push_back(int_key(#name, group, KeyRole::role, &Config::name, lo, hi, meaning));
#define ILGM_REAL(name, def, lo, hi, unit, group, role, meaning) \
  k.push_back(real_key(#name, group, KeyRole::role, &Config::name, lo, hi, unit, meaning));
#define ILGM_BOOL(name, def, group, role, meaning) \
  k.push_back(bool_key(#name, group, KeyRole::role, &Config::name, meaning));
#define ILGM_STRING(name, def, choices, group, role, meaning) \
  k.push_back(string_key(#name, group, KeyRole::role, &Config::name, {ILGM_UNPAREN choices}, meaning));
#define ILGM_LIST(name, n, def, lo, hi, unit, group, role, meaning) \
  k.push_back(list_key(#name, group, KeyRole::role, &Config::name, lo, hi, unit, meaning));
#include "ilgm/core/config_keys.inc"
#undef ILGM_INT
#undef ILGM_REAL
#undef ILGM_BOOL
#undef ILGM_STRING
#undef ILGM_LIST
  return k;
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

namespace {

const std::vector<std::string>& key_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& k : config_keys()) n.push_back(k.name);
    return n;
  }();
  return names;
}

}  // namespace

std::string unknown_key_message(std::string_view name) {
  return "unknown key" + did_you_mean(name, key_names());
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
    throw InputError(where, unknown_key_message(key));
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
                     unknown_key_message(key));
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

namespace {

std::string sorted_json(const Config& config, bool science_only) {
  nlohmann::json j = nlohmann::json::object();  // std::map-backed: keys come out sorted
  for (const auto& k : config_keys()) {
    if (science_only && k.role != KeyRole::Science) continue;
    std::visit([&](const auto& v) { j[k.name] = v; }, k.get(config));
  }
  return j.dump();
}

}  // namespace

std::string canonical_json(const Config& config) { return sorted_json(config, false); }

std::string identity_json(const Config& config) { return sorted_json(config, true); }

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
    throw InputError("unknown preset '" + std::string(name) + "'" +
                     did_you_mean(name, preset_names()) +
                     " (presets: SE1a, SE1b, SE2, SE3a, SE3b, SE4)");
  }
  return c;
}

}  // namespace ilgm
