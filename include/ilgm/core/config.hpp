// ilgm/core/config.hpp — every knob of ILGM in one configuration structure.
//
// Config holds every parameter of docs/MODEL.md and of the paper's tables (Appendix 3) with
// its default. Its fields and the key registry (config_keys()) are both generated from one
// list, config_keys.inc, which gives each key's default, range, unit, group, role and meaning
// (and, beside a key whose default is a modeling decision, the reason for it). Sweep files,
// `--set`, `ilgm presets`, the canonical JSON stored in every result file and the run identity
// are all built from the registry.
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

#define ILGM_UNPAREN(...) __VA_ARGS__

/// Every knob of ILGM, one field per key of config_keys.inc, with its default.
struct Config {
#define ILGM_INT(name, def, lo, hi, group, role, meaning) std::int64_t name = def;
#define ILGM_REAL(name, def, lo, hi, unit, group, role, meaning) double name = def;
#define ILGM_BOOL(name, def, group, role, meaning) bool name = def;
#define ILGM_STRING(name, def, choices, group, role, meaning) std::string name = def;
#define ILGM_LIST(name, n, def, lo, hi, unit, group, role, meaning) \
  std::array<double, n> name{ILGM_UNPAREN def};
#include "ilgm/core/config_keys.inc"
#undef ILGM_INT
#undef ILGM_REAL
#undef ILGM_BOOL
#undef ILGM_STRING
#undef ILGM_LIST
};

// ---- the key registry --------------------------------------------------------------------------

enum class ValueType { Bool, Int, Real, String, RealList };

/// Science: part of a run's identity. RunOption: what is recorded or measured and test
/// switches, left out of the identity (config_keys.inc).
enum class KeyRole { Science, RunOption };

/// A value as a user writes it.
using Value = std::variant<bool, std::int64_t, double, std::string, std::vector<double>>;

struct KeySpec {
  std::string name;
  std::string group;    ///< "session", "layers", "condition", "object", "arm", "reach", ...
  ValueType type;
  KeyRole role = KeyRole::Science;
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
/// "unknown key", with " (did you mean 'X'?)" when a valid key is near.
std::string unknown_key_message(std::string_view name);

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
/// The canonical JSON text of the configuration's Science keys only: a run's identity (its
/// configuration hash, key and seed derive from it, docs/SWEEPS.md "Run identity").
std::string identity_json(const Config& config);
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
