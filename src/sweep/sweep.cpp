// Sweep files -> run lists. The format is docs/SWEEPS.md; the API is ilgm/sweep/sweep.hpp.
//
// A file is read in two steps: parse_sweep_file() turns the TOML tree into a SweepFile (every
// value already checked against its key, every structural rule enforced, each item carrying
// its source location), then load_sweep() resolves the base chain, applies the overrides and
// expands the grid.
#include "ilgm/sweep/sweep.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <unordered_set>

#include "ilgm/core/hash.hpp"
#include "ilgm/core/rng.hpp"
#include "ilgm/core/suggest.hpp"
#include "ilgm/learn/circuit.hpp"

namespace ilgm::engine {
namespace {

namespace fs = std::filesystem;

// ---- values with their source -------------------------------------------------------------------

/// A fixed setting ([set] or --set).
struct Setting {
  std::string key;
  Value value;
  SourceLocation where;
};

/// One swept key and its values, in order.
struct Column {
  std::string key;
  std::vector<Value> values;
  SourceLocation where;  ///< the key's line
};

/// One dimension of the grid: a [product] axis (one column) or a [[zip]] group (paired columns
/// of equal length).
struct Dimension {
  std::vector<Column> columns;
  SourceLocation where;  ///< the axis key or the [[zip]] header
  bool zip = false;
  std::size_t size() const { return columns.front().values.size(); }
};

/// One sweep file as written (before its base is resolved).
struct SweepFile {
  fs::path path;      ///< for opening files relative to this one
  std::string shown;  ///< the path as shown in messages
  std::string name;
  std::string base;
  SourceLocation base_where;
  std::uint64_t master_seed = 0;
  std::string description;
  std::vector<Setting> set;
  std::vector<Dimension> dims;  ///< product axes, then zip groups, each in file order
  std::vector<std::int64_t> replicates{0};
  OutputSettings output;
  std::string text;  ///< the file as read ("" for a preset given on the command line)
};

SourceLocation at(const std::string& file, const toml::source_region& region,
                  const std::string& key = "") {
  return SourceLocation{file, static_cast<int>(region.begin.line), key};
}

bool before(const toml::source_region& a, const toml::source_region& b) {
  return std::make_pair(a.begin.line, a.begin.column) <
         std::make_pair(b.begin.line, b.begin.column);
}

/// The entries of a TOML table in file order (toml++ keeps them sorted by name).
std::vector<std::pair<const toml::key*, const toml::node*>> in_file_order(const toml::table& t) {
  std::vector<std::pair<const toml::key*, const toml::node*>> entries;
  for (const auto& [k, v] : t) entries.emplace_back(&k, &v);
  std::stable_sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    return before(a.first->source(), b.first->source());
  });
  return entries;
}

std::string describe_node(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "a list";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    default:
      return "a date or time";
  }
}

/// "unknown ... 'x' (did you mean 'y'? valid: ...)" among a fixed set of words; without the
/// suggestion when no word is close (ilgm/core/suggest.hpp).
[[noreturn]] void unknown_word(const SourceLocation& where, const std::string& what,
                               const std::string& word, const std::vector<std::string>& valid) {
  std::string all;
  for (const auto& v : valid) all += (all.empty() ? "" : ", ") + v;
  const std::string best = nearest(word, valid);
  throw InputError(where, "unknown " + what + " '" + word + "' (" +
                              (best.empty() ? "" : "did you mean '" + best + "'? ") +
                              "valid: " + all + ")");
}

double tidy_zero(double x) { return x == 0.0 ? 0.0 : x; }  // -0.0 would change the JSON

/// Makes equal values equal as Values: integers of a number key become doubles, -0 becomes 0.
Value normalized(const KeySpec& spec, Value v) {
  if (spec.type == ValueType::Real && std::holds_alternative<std::int64_t>(v)) {
    v = static_cast<double>(std::get<std::int64_t>(v));
  }
  if (auto* x = std::get_if<double>(&v)) *x = tidy_zero(*x);
  if (auto* list = std::get_if<std::vector<double>>(&v)) {
    for (double& x : *list) x = tidy_zero(x);
  }
  return v;
}

const KeySpec& key_spec(const std::string& name, SourceLocation where) {
  where.key = name;
  const KeySpec* spec = find_key(name);
  if (spec == nullptr) {
    throw InputError(where, unknown_key_message(name));
  }
  return *spec;
}

/// Checks type and range of `v` for `spec` (set_value on a scratch configuration).
void check_value(const KeySpec& spec, const Value& v, const SourceLocation& where) {
  Config scratch;
  set_value(scratch, spec.name, v, where);
}

/// The value of one TOML node for `spec`, checked for type and range.
Value read_value(const KeySpec& spec, const toml::node& node, const SourceLocation& where) {
  Value v;
  if (const auto* b = node.as_boolean()) {
    v = b->get();
  } else if (const auto* i = node.as_integer()) {
    v = i->get();
  } else if (const auto* x = node.as_floating_point()) {
    v = x->get();
  } else if (const auto* s = node.as_string()) {
    v = s->get();
  } else if (const auto* array = node.as_array()) {
    if (spec.type != ValueType::RealList) {
      throw InputError(where, "wrong type: expected " + type_name(spec.type) +
                                  ", got a list (to sweep a key, put it in [product] or [[zip]])");
    }
    std::vector<double> list;
    for (const auto& e : *array) {
      if (const auto* ei = e.as_integer()) {
        list.push_back(static_cast<double>(ei->get()));
      } else if (const auto* ex = e.as_floating_point()) {
        list.push_back(ex->get());
      } else {
        throw InputError(where, "wrong type: expected a list of numbers, got " + describe_node(e) +
                                    " in the list");
      }
    }
    v = std::move(list);
  } else {
    throw InputError(
        where, "wrong type: expected " + type_name(spec.type) + ", got " + describe_node(node));
  }
  v = normalized(spec, std::move(v));
  check_value(spec, v, where);
  return v;
}

// ---- ranges -------------------------------------------------------------------------------------

/// Rounds away the floating-point noise of start + i·step: keeps 12 significant digits of the
/// range's scale, so that {start = 0.1, stop = 0.3, step = 0.1} gives exactly 0.1, 0.2, 0.3.
double tidy(double x, double scale) {
  if (!(scale > 0.0) || !std::isfinite(scale)) return tidy_zero(x);
  const int decimals = 12 - static_cast<int>(std::ceil(std::log10(scale)));
  if (decimals < 0 || decimals > 22) return tidy_zero(x);
  double p = 1.0;
  for (int i = 0; i < decimals; ++i) p *= 10.0;  // exact up to 1e22
  return tidy_zero(std::round(x * p) / p);
}

double number(const toml::node& node, const SourceLocation& where, const char* field) {
  if (const auto* i = node.as_integer()) return static_cast<double>(i->get());
  if (const auto* x = node.as_floating_point()) return x->get();
  throw InputError(where, std::string("range field '") + field + "' must be a number, got " +
                              describe_node(node));
}

/// The values of {start, stop, step} or {linspace = [first, last, count]} for a number key.
std::vector<Value> read_range(const KeySpec& spec, const toml::table& t,
                              const SourceLocation& where, const SweepLimits& limits) {
  if (spec.type != ValueType::Int && spec.type != ValueType::Real) {
    throw InputError(where, "a range needs an integer or number key; this key is a " +
                                type_name(spec.type) + " (write the values as a list)");
  }
  const bool integer_key = spec.type == ValueType::Int;
  for (const auto& [k, v] : t) {
    const std::string field(k.str());
    if (field != "start" && field != "stop" && field != "step" && field != "linspace") {
      unknown_word(where, "range field", field, {"start", "stop", "step", "linspace"});
    }
  }
  std::vector<double> raw;
  double scale = 0.0;
  if (const toml::node* lin = t.get("linspace")) {
    if (t.size() != 1)
      throw InputError(
          where, "write either {start, stop, step} or {linspace = [first, last, count]}, not both");
    const auto* a = lin->as_array();
    if (a == nullptr || a->size() != 3 || !(*a)[2].is_integer()) {
      throw InputError(where, "linspace must be [first, last, count] with an integer count");
    }
    const double first = number((*a)[0], where, "linspace first");
    const double last = number((*a)[1], where, "linspace last");
    const std::int64_t count = *(*a)[2].value<std::int64_t>();
    if (count < 1)
      throw InputError(
          where, "empty axis: linspace count must be at least 1, got " + std::to_string(count));
    if (static_cast<std::uint64_t>(count) > limits.max_runs)
      throw InputError(where, "linspace count " + std::to_string(count) +
                                  " is more than a sweep may have runs (" +
                                  std::to_string(limits.max_runs) + ")");
    scale = std::max(std::fabs(first), std::fabs(last));
    for (std::int64_t i = 0; i < count; ++i) {
      if (count == 1) {
        raw.push_back(first);
      } else {
        raw.push_back(i == count - 1 ? last
                                     : first + static_cast<double>(i) * (last - first) /
                                                   static_cast<double>(count - 1));
      }
    }
  } else {
    for (const char* f : {"start", "stop", "step"}) {
      if (!t.contains(f))
        throw InputError(where,
                         std::string("range needs start, stop and step (missing '") + f + "')");
    }
    if (integer_key && !(t.get("start")->is_integer() && t.get("stop")->is_integer() &&
                         t.get("step")->is_integer())) {
      throw InputError(where,
                       "wrong type: a range of an integer key needs integer start, stop and step");
    }
    const double start = number(*t.get("start"), where, "start");
    const double stop = number(*t.get("stop"), where, "stop");
    const double step = number(*t.get("step"), where, "step");
    if (!(step != 0.0) || !std::isfinite(step) || !std::isfinite(start) || !std::isfinite(stop)) {
      throw InputError(where, "range step must be a finite non-zero number");
    }
    // Inclusive: stop is part of the range when it is reached within 1e-9 of a step.
    const double span = (stop - start) / step;
    if (span < -1e-9) {
      throw InputError(where,
                       "empty axis: the range from start to stop never reaches stop with this step "
                       "(sign of step?)");
    }
    if (span + 1.0 > static_cast<double>(limits.max_runs))
      throw InputError(where, "range has more values than a sweep may have runs (" +
                                  std::to_string(limits.max_runs) + "); check the step");
    const auto count = static_cast<std::int64_t>(std::floor(span + 1e-9)) + 1;
    scale = std::max({std::fabs(start), std::fabs(stop), std::fabs(step)});
    for (std::int64_t i = 0; i < count; ++i) raw.push_back(start + static_cast<double>(i) * step);
  }
  std::vector<Value> values;
  for (double x : raw) {
    Value v;
    if (integer_key) {
      if (x != std::round(x)) {
        std::ostringstream msg;
        msg << "wrong type: the range gives " << x << ", not an integer";
        throw InputError(where, msg.str());
      }
      v = static_cast<std::int64_t>(std::llround(x));
    } else {
      v = tidy(x, scale);
    }
    check_value(spec, v, where);
    values.push_back(std::move(v));
  }
  return values;
}

// ---- axes ---------------------------------------------------------------------------------------

/// A swept key: a list, a range or a linspace, every value checked for type and range.
Column read_column(const std::string& file, const toml::key& key, const toml::node& node,
                   const SweepLimits& limits) {
  const SourceLocation where = at(file, key.source(), std::string(key.str()));
  const KeySpec& spec = key_spec(where.key, where);
  if (spec.role == KeyRole::RunOption) {
    throw InputError(where,
                     "is a run option (what is recorded or tested), not part of a run's identity: "
                     "runs that differ only in it would share their keys; set it in [set] or "
                     "with --set, and sweep into separate --output directories to compare values");
  }
  Column col{spec.name, {}, where};
  if (const auto* array = node.as_array()) {
    if (spec.type == ValueType::RealList && !array->empty() && !array->front().is_array()) {
      throw InputError(
          where, "wrong type: an axis over a list-typed key is a list of lists, e.g. " + spec.name +
                     " = [" + format_value(spec.get(Config{})) + ", ...]");
    }
    for (const auto& e : *array) {
      const SourceLocation ew = at(file, e.source(), spec.name);
      if (spec.type != ValueType::RealList && e.is_array()) {
        throw InputError(ew,
                         "wrong type: expected " + type_name(spec.type) + " values, got a list");
      }
      col.values.push_back(read_value(spec, e, ew));
    }
  } else if (const auto* table = node.as_table()) {
    col.values = read_range(spec, *table, where, limits);
  } else {
    throw InputError(where,
                     "an axis needs a list of values, {start, stop, step} or {linspace = "
                     "[first, last, count]}, got " +
                         describe_node(node) + " (a fixed value goes in [set])");
  }
  if (col.values.empty()) throw InputError(where, "empty axis: no values");
  return col;
}

/// The first repeat among `count` items, in their order, as (earlier position, position), if
/// any; `less(i, j)` orders the items by value. Sorting positions, 8 bytes an item, rather than a
/// set of values: an axis may have a million values.
template <class Less>
std::optional<std::pair<std::size_t, std::size_t>> first_repeat(std::size_t count, Less less) {
  std::vector<std::size_t> order(count);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), less);  // equal values stay in their order
  std::optional<std::pair<std::size_t, std::size_t>> found;
  std::size_t first = 0;  // where the group of equal values starts: its earliest occurrence
  for (std::size_t i = 1; i < count; ++i) {
    if (less(order[i - 1], order[i])) {
      first = i;
    } else if (!found || order[i] < found->second) {
      found = std::make_pair(order[first], order[i]);
    }
  }
  return found;
}

/// Throws if a [product] axis repeats a value (two runs would be identical).
void check_values_distinct(const Column& col) {
  const auto repeat = first_repeat(col.values.size(), [&](std::size_t a, std::size_t b) {
    return col.values[a] < col.values[b];
  });
  if (!repeat) return;
  throw InputError(col.where, "duplicate value " + format_value(col.values[repeat->second]) +
                                  " (values " + std::to_string(repeat->first + 1) + " and " +
                                  std::to_string(repeat->second + 1) +
                                  " of the axis): two runs would be identical");
}

/// Throws if two rows of a zip group are equal (two runs would be identical).
void check_rows_distinct(const Dimension& dim, const std::string& context) {
  const auto repeat = first_repeat(dim.size(), [&](std::size_t a, std::size_t b) {
    for (const auto& c : dim.columns) {
      if (c.values[a] < c.values[b]) return true;
      if (c.values[b] < c.values[a]) return false;
    }
    return false;
  });
  if (!repeat) return;
  std::string text;
  for (const auto& c : dim.columns)
    text += c.key + "=" + format_value(c.values[repeat->second]) + " ";
  SourceLocation where = dim.where;
  where.key = dim.columns.front().key;
  throw InputError(where, context + "rows " + std::to_string(repeat->first + 1) + " and " +
                              std::to_string(repeat->second + 1) +
                              " of this [[zip]] are identical (" + text.substr(0, text.size() - 1) +
                              "): two runs would be identical");
}

Dimension read_zip(const std::string& file, const toml::table& t, const SweepLimits& limits) {
  Dimension dim;
  dim.zip = true;
  dim.where = at(file, t.source());
  for (const auto& [k, v] : in_file_order(t)) {
    dim.columns.push_back(read_column(file, *k, *v, limits));
  }
  if (dim.columns.empty()) throw InputError(dim.where, "empty [[zip]] group: it has no keys");
  const Column& first = dim.columns.front();
  for (const Column& c : dim.columns) {
    if (c.values.size() != first.values.size()) {
      throw InputError(c.where, "zip lists of unequal length: '" + first.key + "' (line " +
                                    std::to_string(first.where.line) + ") has " +
                                    std::to_string(first.values.size()) + " values, '" + c.key +
                                    "' has " + std::to_string(c.values.size()));
    }
  }
  check_rows_distinct(dim, "");
  return dim;
}

std::vector<std::int64_t> read_seeds(const std::string& file, const toml::table& t,
                                     const SweepLimits& limits) {
  const SourceLocation where = at(file, t.source(), "seeds");
  std::vector<std::int64_t> replicates;
  for (const auto& [k, v] : in_file_order(t)) {
    const std::string field(k->str());
    const SourceLocation kw = at(file, k->source(), field);
    if (field == "replicates") {
      if (!v->is_integer())
        throw InputError(kw, "wrong type: expected an integer count, got " + describe_node(*v));
      const std::int64_t n = *v->value<std::int64_t>();
      if (n < 1)
        throw InputError(kw, "empty sweep: " + std::to_string(n) + " replicates (need at least 1)");
      if (static_cast<std::uint64_t>(n) > limits.max_runs)
        throw InputError(kw, "value " + std::to_string(n) + " out of range [1, " +
                                 std::to_string(limits.max_runs) + "] (the runs a sweep may have)");
      for (std::int64_t r = 0; r < n; ++r) replicates.push_back(r);
    } else if (field == "list") {
      const auto* a = v->as_array();
      if (a == nullptr)
        throw InputError(
            kw, "wrong type: expected a list of replicate indices, got " + describe_node(*v));
      if (a->empty()) throw InputError(kw, "empty sweep: the replicate list is empty");
      std::set<std::int64_t> seen;
      for (const auto& e : *a) {
        const SourceLocation ew = at(file, e.source(), field);
        if (!e.is_integer())
          throw InputError(ew,
                           "wrong type: replicate indices are integers, got " + describe_node(e));
        const std::int64_t r = *e.value<std::int64_t>();
        if (r < 0)
          throw InputError(
              ew, "value " + std::to_string(r) + " out of range: replicate indices are >= 0");
        if (!seen.insert(r).second)
          throw InputError(
              ew, "duplicate replicate " + std::to_string(r) + ": two runs would be identical");
        replicates.push_back(r);
      }
    } else {
      unknown_word(kw, "[seeds] key", field, {"replicates", "list"});
    }
  }
  if (t.size() > 1)
    throw InputError(where, "[seeds] takes either replicates = N or list = [...], not both");
  if (replicates.empty()) throw InputError(where, "[seeds] needs replicates = N or list = [...]");
  return replicates;
}

OutputSettings read_output(const std::string& file, const toml::table& t) {
  OutputSettings out;
  for (const auto& entry : in_file_order(t)) {
    const toml::key* k = entry.first;
    const toml::node* v = entry.second;
    const std::string field(k->str());
    const SourceLocation kw = at(file, k->source(), field);
    auto expect = [&](bool ok, const char* type) {
      if (!ok)
        throw InputError(
            kw, std::string("wrong type: expected ") + type + ", got " + describe_node(*v));
    };
    if (field == "dir") {
      expect(v->is_string(), "a string");
      out.dir = *v->value<std::string>();
      if (out.dir.empty()) throw InputError(kw, "the output directory must not be empty");
    } else if (field == "weights") {
      expect(v->is_boolean(), "a boolean");
      out.write_weights = *v->value<bool>();
    } else if (field == "enabled") {
      expect(v->is_boolean(), "a boolean");
      out.enabled = *v->value<bool>();
    } else if (field == "compression" || field == "weights_compression") {
      expect(v->is_integer(), "an integer");
      const std::int64_t level = *v->value<std::int64_t>();
      if (level < 0 || level > 9)
        throw InputError(kw, "value " + std::to_string(level) + " out of range [0, 9]");
      (field == "compression" ? out.compression : out.weights_compression) =
          static_cast<int>(level);
    } else {
      unknown_word(kw, "[output] key", field,
                   {"dir", "weights", "compression", "weights_compression", "enabled"});
    }
  }
  return out;
}

bool valid_name(const std::string& name) {
  if (name.empty() || name == "." || name == "..") return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}

/// The largest sweep file (and base sweep file) read, in bytes (docs/SWEEPS.md, "Limits"): the
/// largest committed sweep is under 1 KB, so anything near this is not a sweep file.
constexpr std::uintmax_t kMaxSweepFileBytes = std::uintmax_t{1} << 20;  // 1 MiB

std::string read_text(const fs::path& path, const SourceLocation& where, const std::string& what) {
  const std::string cannot = "cannot read " + what + " '" + path.string() + "': ";
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);  // follows symbolic links
  if (!fs::exists(status)) throw InputError(where, cannot + "no such file");
  if (fs::is_directory(status)) throw InputError(where, cannot + "it is a directory");
  // A FIFO, a device (/dev/zero) or a socket could be read forever or block: regular files only.
  if (!fs::is_regular_file(status))
    throw InputError(where, cannot + "it is not a regular file (a FIFO or a device?)");
  const std::string too_large =
      cannot + "larger than the limit of " + std::to_string(kMaxSweepFileBytes) + " bytes (1 MiB)";
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!ec && size > kMaxSweepFileBytes) throw InputError(where, too_large);
  std::ifstream in(path, std::ios::binary);
  if (!in.is_open()) throw InputError(where, cannot + "cannot open it");
  // Read at most one byte more than the limit: the file may have grown since it was measured.
  std::string text(static_cast<std::size_t>(kMaxSweepFileBytes) + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw InputError(where, cannot + "read error");
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxSweepFileBytes) throw InputError(where, too_large);
  return text;
}

/// Parses and checks one sweep file (its base is not resolved here). `where` is the location
/// that refers to it (the base key of the including file), or empty for the top file.
SweepFile parse_sweep_file(const fs::path& path, const std::string& shown,
                           const SourceLocation& where, const SweepLimits& limits) {
  const std::string text =
      read_text(path, where.file.empty() ? SourceLocation{shown, 0, ""} : where,
                where.file.empty() ? "sweep file" : "base sweep file");
  toml::table root;
  try {
    root = toml::parse(text, std::string_view(shown));
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << shown << ':' << e.source().begin.line << ':' << e.source().begin.column
        << ": TOML syntax error: " << e.description();
    throw InputError(msg.str());
  }
  SweepFile f;
  f.text = text;
  f.path = path;
  f.shown = shown;
  f.name = path.stem().string();
  bool named = false;  // an explicit name = (else the stem names the sweep)
  const std::string& file = shown;
  // Every key of the file, in file order, for "swept twice" / "fixed and swept" errors.
  std::vector<std::pair<SourceLocation, std::string>> occurrences;  // (where, section)
  std::vector<Dimension> product, zips;
  bool has_base = false;
  for (const auto& entry : in_file_order(root)) {
    const toml::key* k = entry.first;
    const toml::node* v = entry.second;
    const std::string field(k->str());
    const SourceLocation kw = at(file, k->source(), field);
    auto expect_table = [&]() -> const toml::table& {
      if (!v->is_table())
        throw InputError(kw, "'" + field + "' must be a table: write [" + field + "]");
      return *v->as_table();
    };
    auto expect_string = [&]() -> std::string {
      if (!v->is_string())
        throw InputError(kw, "wrong type: expected a string, got " + describe_node(*v));
      return *v->value<std::string>();
    };
    if (field == "name") {
      f.name = expect_string();
      named = true;
      if (!valid_name(f.name))
        throw InputError(
            kw, "sweep name '" + f.name +
                    "' must be letters, digits, '_', '-' or '.' (it names the results directory)");
    } else if (field == "base") {
      f.base = expect_string();
      f.base_where = kw;
      has_base = true;
    } else if (field == "master_seed") {
      if (!v->is_integer())
        throw InputError(kw, "wrong type: expected an integer, got " + describe_node(*v));
      const std::int64_t s = *v->value<std::int64_t>();
      if (s < 0)
        throw InputError(kw,
                         "value " + std::to_string(s) + " out of range: the master seed is >= 0");
      f.master_seed = static_cast<std::uint64_t>(s);
    } else if (field == "description") {
      f.description = expect_string();
    } else if (field == "set") {
      for (const auto& [sk, sv] : in_file_order(expect_table())) {
        const SourceLocation w = at(file, sk->source(), std::string(sk->str()));
        const KeySpec& spec = key_spec(w.key, w);
        f.set.push_back(
            Setting{spec.name, read_value(spec, *sv, at(file, sv->source(), spec.name)), w});
        occurrences.emplace_back(w, "[set]");
      }
    } else if (field == "product") {
      for (const auto& [pk, pv] : in_file_order(expect_table())) {
        Dimension dim;
        dim.columns.push_back(read_column(file, *pk, *pv, limits));
        check_values_distinct(dim.columns.front());
        dim.where = dim.columns.front().where;
        occurrences.emplace_back(dim.where, "[product]");
        product.push_back(std::move(dim));
      }
    } else if (field == "zip") {
      const auto* groups = v->as_array();
      if (groups == nullptr || !groups->is_array_of_tables()) {
        throw InputError(kw, "'zip' must be an array of tables: write each group as [[zip]]");
      }
      for (const auto& g : *groups) {
        zips.push_back(read_zip(file, *g.as_table(), limits));
        for (const auto& c : zips.back().columns) occurrences.emplace_back(c.where, "[[zip]]");
      }
    } else if (field == "seeds") {
      f.replicates = read_seeds(file, expect_table(), limits);
    } else if (field == "output") {
      f.output = read_output(file, expect_table());
    } else if (find_key(field) != nullptr) {
      throw InputError(kw,
                       "a configuration key at the top level: put it in [set] (fixed) or in "
                       "[product] / [[zip]] (swept)");
    } else {
      unknown_word(kw, "top-level key", field,
                   {"name", "base", "master_seed", "description", "set", "product", "zip", "seeds",
                    "output"});
    }
  }
  // The top file's stem names the sweep unless it says name = : it names the results
  // directory just the same ("...toml" has stem "..", which would write next to results/).
  if (!named && where.file.empty() && !valid_name(f.name)) {
    throw InputError(SourceLocation{file, 0, ""},
                     "the file name gives the sweep name '" + f.name +
                         "', which must be letters, digits, '_', '-' or '.' and not '.' or '..' "
                         "(it names the results directory): rename the file or write name = "
                         "\"...\"");
  }
  if (!has_base) {
    throw InputError(SourceLocation{file, 1, "base"},
                     "missing: every sweep needs base = \"SE1a\" (a preset: SE1a, SE1b, SE2, SE3a, "
                     "SE3b, SE4) or base = \"other.toml\"");
  }
  std::stable_sort(occurrences.begin(), occurrences.end(),
                   [](const auto& a, const auto& b) { return a.first.line < b.first.line; });
  std::map<std::string, const std::pair<SourceLocation, std::string>*> first_seen;
  for (const auto& occurrence : occurrences) {
    const auto [it, fresh] = first_seen.emplace(occurrence.first.key, &occurrence);
    if (!fresh) {
      const auto& earlier = *it->second;
      const bool fixed = earlier.second == "[set]" || occurrence.second == "[set]";
      throw InputError(occurrence.first,
                       std::string(fixed ? "both fixed and swept" : "swept twice") + ": also in " +
                           earlier.second + " at line " + std::to_string(earlier.first.line) +
                           " (a key can be in one place only)");
    }
  }
  f.dims = std::move(product);
  for (auto& z : zips) f.dims.push_back(std::move(z));
  return f;
}

bool names_a_file(const std::string& base) {
  return base.find('/') != std::string::npos ||
         (base.size() > 5 && base.compare(base.size() - 5, 5, ".toml") == 0);
}

/// The configuration `file` starts from: its base resolved recursively, with the [set] of
/// every base sweep file applied. `origin` receives where each fixed key was last set;
/// `chain` holds the files being resolved (for cycle detection); `root` receives the preset at
/// the end of the chain.
Config resolve_base(const SweepFile& file, std::vector<std::pair<fs::path, std::string>>& chain,
                    std::map<std::string, SourceLocation>& origin, std::string& root,
                    const SweepLimits& limits) {
  if (!names_a_file(file.base)) {
    try {
      root = file.base;
      return preset(file.base);
    } catch (const InputError& e) {
      throw InputError(file.base_where,
                       std::string(e.what()) + "; a base sweep file ends in .toml");
    }
  }
  const fs::path path = (file.path.parent_path() / file.base).lexically_normal();
  std::error_code ec;
  const fs::path canonical = fs::weakly_canonical(path, ec);
  for (const auto& [p, shown] : chain) {
    if (p == canonical) {
      std::string cycle;
      for (const auto& link : chain) cycle += link.second + " -> ";
      throw InputError(file.base_where, "base cycle: " + cycle + path.string());
    }
  }
  const SweepFile base = parse_sweep_file(path, path.string(), file.base_where, limits);
  chain.emplace_back(canonical, base.shown);
  Config config = resolve_base(base, chain, origin, root, limits);
  chain.pop_back();
  for (const auto& s : base.set) {
    set_value(config, s.key, s.value, s.where);
    origin[s.key] = s.where;
  }
  return config;
}

/// One --set: a key and its values (one value fixes the key, several make it an axis).
struct Override {
  std::string key;
  std::vector<Value> values;
  SourceLocation where;
  std::string text;  ///< as given
};

std::string trim_blanks(std::string s) {
  const auto first = s.find_first_not_of(" \t");
  const auto last = s.find_last_not_of(" \t");
  return first == std::string::npos ? std::string() : s.substr(first, last - first + 1);
}

/// The comma-separated elements of `text` (commas inside [...] or "..." do not separate).
std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> parts(1);
  int depth = 0;
  bool quoted = false;
  for (const char c : text) {
    if (c == '"') quoted = !quoted;
    if (!quoted && c == '[') ++depth;
    if (!quoted && c == ']') --depth;
    if (!quoted && depth == 0 && c == ',') {
      parts.emplace_back();
    } else {
      parts.back() += c;
    }
  }
  for (auto& p : parts) p = trim_blanks(p);
  return parts;
}

Override parse_override(const std::string& text) {
  const std::size_t eq = text.find('=');
  const SourceLocation flag{"--set", 0, ""};
  if (eq == std::string::npos || eq == 0) {
    throw InputError(flag, "'" + text + "': expected KEY=VALUE");
  }
  const std::string key = trim_blanks(text.substr(0, eq));
  const SourceLocation where{"--set", 0, key};
  const KeySpec& spec = key_spec(key, where);
  const std::string value_text = trim_blanks(text.substr(eq + 1));
  std::vector<std::string> elements = split_list(value_text);
  if (spec.type == ValueType::RealList) {
    // "1,2,3" and "[1,2,3]" are one list (the --set syntax of a list key); only bracketed
    // lists separated by commas are several values.
    const bool all_bracketed =
        elements.size() > 1 && std::all_of(elements.begin(), elements.end(), [](const auto& e) {
          return e.size() >= 2 && e.front() == '[' && e.back() == ']';
        });
    if (!all_bracketed) elements = {value_text};
  }
  Override o{spec.name, {}, where, text};
  for (std::size_t i = 0; i < elements.size(); ++i) {
    if (elements[i].empty()) {
      throw InputError(where, elements.size() == 1
                                  ? std::string("empty value (write KEY=VALUE or KEY=V1,V2,...)")
                                  : "element " + std::to_string(i + 1) + " of the list '" +
                                        value_text + "' is empty");
    }
    Value v = normalized(spec, parse_value_text(spec, elements[i], where));
    check_value(spec, v, where);
    o.values.push_back(std::move(v));
  }
  if (o.values.size() > 1 && spec.role == KeyRole::RunOption) {
    throw InputError(where,
                     "is a run option (what is recorded or tested), not part of a run's identity: "
                     "it cannot be swept (runs that differ only in it would share their keys); "
                     "give one value, and use separate --output directories to compare values");
  }
  return o;
}

/// Applies a --set with several values: the key becomes a [product] axis (replacing the values
/// of the file's axis of that key, or appended after the file's axes).
void apply_axis_override(std::vector<Dimension>& dims, const Override& o) {
  Column col{o.key, o.values, o.where};
  check_values_distinct(col);
  for (auto& d : dims) {
    for (auto& c : d.columns) {
      if (c.key != o.key) continue;
      if (d.zip) {
        throw InputError(o.where, "is paired with other keys in the [[zip]] group at " +
                                      d.where.file + ":" + std::to_string(d.where.line) +
                                      ": a list in --set cannot replace one column of it (give "
                                      "one value to fix the key, or edit the file)");
      }
      c = std::move(col);
      return;
    }
  }
  Dimension dim;
  dim.columns.push_back(std::move(col));
  dim.where = o.where;
  // After the last [product] axis, before the [[zip]] groups: the order a file gives them.
  const auto first_zip =
      std::find_if(dims.begin(), dims.end(), [](const Dimension& d) { return d.zip; });
  dims.insert(first_zip, std::move(dim));
}

/// Fixes `key` in the grid: removes it from its axis (a product axis disappears; a zip group
/// loses that column and must keep its rows distinct).
void remove_from_axes(std::vector<Dimension>& dims, const Override& override_) {
  for (auto d = dims.begin(); d != dims.end(); ++d) {
    auto& cols = d->columns;
    const auto c = std::find_if(cols.begin(), cols.end(),
                                [&](const Column& col) { return col.key == override_.key; });
    if (c == cols.end()) continue;
    cols.erase(c);
    if (cols.empty()) {
      dims.erase(d);
    } else {
      check_rows_distinct(
          *d, "after --set " + override_.key + "=" + format_value(override_.values.front()) + ", ");
    }
    return;
  }
}

std::string describe_point(const std::map<std::string, Value>& varied) {
  std::string text;
  for (const auto& [k, v] : varied)
    text += (text.empty() ? "" : ", ") + k + " = " + format_value(v);
  return text;
}

/// validate() and the learner's memory bound, with the error moved to where the offending key
/// was set. If the sweep never set it (its value comes from the base), the error points at a key
/// the message names that the sweep did set ("must not exceed MAXBABBLE" -> the MAXBABBLE line),
/// else at the base line.
void validate_at(const Config& config, const std::vector<Dimension>& dims,
                 const std::map<std::string, SourceLocation>& origin,
                 const std::map<std::string, Value>& varied, const SourceLocation& base_line,
                 const std::string& preset_name) {
  try {
    validate(config, {});
    learn::check_learner_memory(config);  // before any run allocates it (docs/SWEEPS.md)
  } catch (const InputError& e) {
    const std::string key = e.where().key;
    std::string message = std::string(e.what()).substr(e.where().prefix().size());
    std::map<std::string, SourceLocation> set_by_sweep = origin;
    for (const auto& d : dims) {
      for (const auto& c : d.columns) set_by_sweep[c.key] = c.where;
    }
    SourceLocation where = base_line;
    if (const auto it = set_by_sweep.find(key); it != set_by_sweep.end()) {
      where = it->second;
    } else {
      message += " (" + key + " = " + format_value(get_value(config, key)) +
                 " is the value of preset " + preset_name + ")";
      std::size_t longest = 0;
      for (const auto& [name, at] : set_by_sweep) {
        if (name.size() > longest && message.find(name) != std::string::npos)
          where = at, longest = name.size();
      }
    }
    where.key = key;
    throw InputError(
        where,
        message + (varied.empty() ? "" : " (in the run with " + describe_point(varied) + ")"));
  }
}

/// One configuration's identity, shared by its replicates.
struct Identity {
  std::string config_json;  ///< canonical_json: every key
  std::string identity;     ///< identity_json: the Science keys
  std::uint64_t hash = 0;   ///< sha256_u64(identity)
};

Identity identity_of(const Config& config) {
  Identity id{canonical_json(config), identity_json(config), 0};
  id.hash = sha256_u64(id.identity);
  return id;
}

RunSpec run_of(const Config& config, const Identity& id, std::int64_t replicate,
               std::uint64_t master_seed) {
  RunSpec run;
  run.config = config;
  run.config_json = id.config_json;
  run.config_hash = id.hash;
  run.replicate = replicate;
  run.key = run_key(id.identity, replicate);
  run.seed = derive_seed({master_seed, id.hash, static_cast<std::uint64_t>(replicate)});
  return run;
}

/// `text` as a TOML basic string.
std::string toml_string(const std::string& text) {
  std::string out = "\"";
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04X", c);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

/// A value as TOML: format_value() writes numbers that read back to the same double, and the
/// string keys take only their choices (identifiers), but strings are escaped all the same.
std::string toml_value(const Value& v) {
  if (const auto* text = std::get_if<std::string>(&v)) return toml_string(*text);
  return format_value(v);
}

std::string toml_list(const std::vector<Value>& values) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) out += (i ? ", " : "") + toml_value(values[i]);
  return out + "]";
}

/// The sweep as one sweep file whose base is the preset at the end of the base chain (see
/// Sweep::expanded). [set] holds every key the sweep fixes to a value other than the preset's.
std::string expanded_text(const Sweep& sweep, const SweepFile& file, const Config& fixed,
                          const std::string& root_preset) {
  std::ostringstream out;
  out << "# The sweep '" << sweep.name << "' as one file, written by ilgm run (docs/SWEEPS.md,\n"
      << "# \"The written sweep file\"): 'ilgm run' of this file resumes or reruns the same runs.\n";
  out << "name = " << toml_string(sweep.name) << "\n"
      << "base = " << toml_string(root_preset) << "\n"
      << "master_seed = " << sweep.master_seed << "\n";
  if (!sweep.description.empty()) out << "description = " << toml_string(sweep.description) << "\n";
  std::set<std::string> swept(sweep.axes.begin(), sweep.axes.end());
  const Config base = preset(root_preset);
  std::string set_lines;
  for (const auto& k : config_keys()) {
    if (swept.count(k.name) != 0) continue;
    const Value v = k.get(fixed);
    if (v == k.get(base)) continue;
    set_lines += k.name + " = " + toml_value(v) + "\n";
  }
  if (!set_lines.empty()) out << "\n[set]\n" << set_lines;
  bool product_header = false;
  for (const auto& d : file.dims) {
    if (d.zip) continue;
    if (!product_header) out << "\n[product]\n";
    product_header = true;
    out << d.columns.front().key << " = " << toml_list(d.columns.front().values) << "\n";
  }
  for (const auto& d : file.dims) {
    if (!d.zip) continue;
    out << "\n[[zip]]\n";
    for (const auto& c : d.columns) out << c.key << " = " << toml_list(c.values) << "\n";
  }
  out << "\n[seeds]\n";
  bool counted = true;
  for (std::size_t i = 0; i < file.replicates.size(); ++i)
    counted = counted && file.replicates[i] == static_cast<std::int64_t>(i);
  if (counted) {
    out << "replicates = " << file.replicates.size() << "\n";
  } else {
    out << "list = [";
    for (std::size_t i = 0; i < file.replicates.size(); ++i)
      out << (i ? ", " : "") << file.replicates[i];
    out << "]\n";
  }
  const OutputSettings& o = sweep.output;
  out << "\n[output]\n"
      << "dir = " << toml_string(o.dir) << "\n"
      << "enabled = " << (o.enabled ? "true" : "false") << "\n"
      << "weights = " << (o.write_weights ? "true" : "false") << "\n"
      << "compression = " << o.compression << "\n"
      << "weights_compression = " << o.weights_compression << "\n";
  return out.str();
}

/// The runs of an expanded sweep: configuration points x replicates, run i being replicate
/// i % R of point i / R. It keeps the axes and, per run, its key (8 bytes); a run's
/// configuration is made again when it is asked for.
class Expansion final : public RunTable::Source {
 public:
  Expansion(Config fixed, std::vector<Dimension> dims, std::vector<std::int64_t> replicates,
            std::uint64_t master_seed)
      : fixed_(std::move(fixed)),
        dims_(std::move(dims)),
        replicates_(std::move(replicates)),
        master_seed_(master_seed) {}

  /// The configuration of `point`; with `varied`, also its varied values.
  Config config(std::size_t point, std::map<std::string, Value>* varied) const {
    Config config = fixed_;
    for_each_value(point, [&](const Column& c, const Value& v) {
      set_value(config, c.key, v, c.where);
      if (varied) (*varied)[c.key] = v;
    });
    return config;
  }
  /// Records the next point's identity and its runs' keys (load_sweep, in point order).
  void add_point(const std::string& identity, std::uint64_t hash) {
    point_hash_.push_back(hash);
    for (const std::int64_t r : replicates_) keys_.push_back(*parse_hex16(run_key(identity, r)));
  }
  const std::vector<std::uint64_t>& keys() const { return keys_; }
  const std::vector<Dimension>& dims() const { return dims_; }

  std::size_t size() const override { return keys_.size(); }
  std::string key(std::size_t i) const override { return hex16(keys_[i]); }
  RunId id(std::size_t i) const override {
    RunId id = head(i);
    for_each_value(i / replicates_.size(),
                   [&](const Column& c, const Value& v) { id.varied[c.key] = v; });
    return id;
  }
  RunSpec run(std::size_t i) const override {
    RunSpec run;
    static_cast<RunId&>(run) = head(i);
    run.config = config(i / replicates_.size(), &run.varied);
    run.config_json = canonical_json(run.config);
    return run;
  }

 private:
  /// Calls f(column, value) for each axis column at `point` (the last dimension varies fastest).
  template <class F>
  void for_each_value(std::size_t point, F f) const {
    std::vector<std::size_t> index(dims_.size());
    for (std::size_t d = dims_.size(); d-- > 0;) {
      index[d] = point % dims_[d].size();
      point /= dims_[d].size();
    }
    for (std::size_t d = 0; d < dims_.size(); ++d) {
      for (const auto& c : dims_[d].columns) f(c, c.values[index[d]]);
    }
  }
  /// Run i's key, configuration hash, replicate and seed.
  RunId head(std::size_t i) const {
    RunId id;
    id.key = hex16(keys_[i]);
    id.config_hash = point_hash_[i / replicates_.size()];
    id.replicate = replicates_[i % replicates_.size()];
    id.seed = derive_seed({master_seed_, id.config_hash, static_cast<std::uint64_t>(id.replicate)});
    return id;
  }

  Config fixed_;
  std::vector<Dimension> dims_;
  std::vector<std::int64_t> replicates_;
  std::uint64_t master_seed_;
  std::vector<std::uint64_t> point_hash_;  ///< per point: sha256_u64(identity_json)
  std::vector<std::uint64_t> keys_;        ///< per run
};

}  // namespace

std::string run_key(const std::string& identity, std::int64_t replicate) {
  return sha256_hex(identity + "\n" + std::to_string(replicate)).substr(0, 16);
}

RunSpec make_run(const Config& config, std::int64_t replicate, std::uint64_t master_seed) {
  return run_of(config, identity_of(config), replicate, master_seed);
}

Sweep load_sweep(const std::filesystem::path& path, const std::vector<std::string>& set_overrides,
                 const SweepLimits& limits) {
  SweepArgs args;
  args.source = path.string();
  args.set = set_overrides;
  return load_sweep(args, limits);
}

Sweep load_sweep(const SweepArgs& args, const SweepLimits& limits) {
  ILGM_DEMAND(limits.max_runs >= 1, "SweepLimits::max_runs must be at least 1");
  const std::string shown = args.source;
  const fs::path path(args.source);
  std::error_code ec;
  const std::vector<std::string>& presets = preset_names();
  const bool is_preset = std::find(presets.begin(), presets.end(), args.source) != presets.end();
  const bool from_file = names_a_file(args.source) || (!is_preset && fs::exists(path, ec));
  SweepFile file;
  if (from_file) {
    file = parse_sweep_file(path, shown, {}, limits);
  } else if (is_preset) {
    file.shown = shown;
    file.name = args.source;
    file.base = args.source;
    file.base_where = SourceLocation{"", 0, ""};
  } else {
    std::string all;
    for (const auto& p : presets) all += (all.empty() ? "" : ", ") + p;
    throw InputError("'" + args.source + "': neither a preset" + did_you_mean(args.source, presets) +
                     " (presets: " + all + ") nor a sweep file (no such file; a sweep file "
                     "ends in .toml)");
  }
  std::vector<Override> overrides;
  for (const auto& text : args.set) overrides.push_back(parse_override(text));
  if (args.replicates) {
    const std::int64_t n = *args.replicates;
    if (n < 1 || static_cast<std::uint64_t>(n) > limits.max_runs) {
      throw InputError("--replicates " + std::to_string(n) + ": out of range [1, " +
                       std::to_string(limits.max_runs) + "] (the runs a sweep may have)");
    }
    file.replicates.clear();
    for (std::int64_t r = 0; r < n; ++r) file.replicates.push_back(r);
  }
  if (args.name) {
    if (!valid_name(*args.name)) {
      throw InputError("--name '" + *args.name +
                       "': a sweep name is letters, digits, '_', '-' or '.' and not '.' or '..' "
                       "(it names the results directory)");
    }
    file.name = *args.name;
  }
  if (args.master_seed) file.master_seed = *args.master_seed;
  if (args.output_dir) {
    if (args.output_dir->empty()) throw InputError("--output: must not be empty");
    file.output.dir = *args.output_dir;
  }

  std::map<std::string, SourceLocation> origin;
  std::vector<std::pair<fs::path, std::string>> chain;
  chain.emplace_back(fs::weakly_canonical(path, ec), shown);
  std::string root_preset;
  Config fixed = resolve_base(file, chain, origin, root_preset, limits);
  for (const auto& s : file.set) {
    set_value(fixed, s.key, s.value, s.where);
    origin[s.key] = s.where;
  }
  for (const auto& o : overrides) {
    if (o.values.size() > 1) {
      apply_axis_override(file.dims, o);
      continue;
    }
    remove_from_axes(file.dims, o);
    set_value(fixed, o.key, o.values.front(), o.where);
    origin[o.key] = o.where;
  }

  Sweep sweep;
  sweep.name = file.name;
  sweep.file = shown;
  sweep.base = file.base;
  sweep.master_seed = file.master_seed;
  sweep.description = file.description;
  sweep.output = file.output;
  sweep.source_text = file.text;
  if (sweep.output.dir.empty()) sweep.output.dir = "results/" + sweep.name;
  for (const auto& d : file.dims) {
    for (const auto& c : d.columns) sweep.axes.push_back(c.key);
  }

  std::size_t points = 1;
  for (const auto& d : file.dims) {
    if (points > limits.max_runs / d.size())
      points = limits.max_runs + 1;
    else
      points *= d.size();
  }
  if (points > limits.max_runs / file.replicates.size()) {
    throw InputError(SourceLocation{shown, 0, ""},
                     "the sweep expands to more than " + std::to_string(limits.max_runs) +
                         " runs (docs/SWEEPS.md, \"Limits\"); check the axes");
  }
  const SourceLocation fallback{file.base_where.file, file.base_where.line, ""};
  sweep.expanded = expanded_text(sweep, file, fixed, root_preset);
  auto expansion =
      std::make_shared<Expansion>(fixed, std::move(file.dims), file.replicates, sweep.master_seed);
  const std::vector<Dimension>& dims = expansion->dims();
  for (std::size_t point = 0; point < points; ++point) {
    std::map<std::string, Value> varied;
    const Config config = expansion->config(point, &varied);
    validate_at(config, dims, origin, varied, fallback, root_preset);
    const std::string identity = identity_json(config);
    expansion->add_point(identity, sha256_u64(identity));
  }
  // Distinct axis values, distinct zip rows and distinct replicates make every run unique.
  std::vector<std::uint64_t> sorted = expansion->keys();
  std::sort(sorted.begin(), sorted.end());
  const auto twin = std::adjacent_find(sorted.begin(), sorted.end());
  ILGM_DEMAND(twin == sorted.end(), "duplicate run key " + hex16(*twin) + " in " + shown);
  sweep.fixed = fixed;
  sweep.runs = RunTable(std::move(expansion));
  return sweep;
}

std::filesystem::path expanded_sweep_path(const std::filesystem::path& dir) {
  return dir / "sweep.toml";
}

RunTable shard_runs(const RunTable& runs, int k, int n) {
  if (n < 1 || k < 1 || k > n) {
    throw InputError("--shard " + std::to_string(k) + " --of " + std::to_string(n) +
                     ": need 1 <= K <= N");
  }
  const std::size_t count = runs.size();
  std::vector<std::pair<std::uint64_t, std::size_t>> order(count);  // (key, position)
  for (std::size_t i = 0; i < count; ++i) {
    const std::string key = runs.key(i);
    const auto bits = parse_hex16(key);
    ILGM_DEMAND(bits.has_value(), "run key '" + key + "' is not 16 hex digits");
    order[i] = {*bits, i};
  }
  std::sort(order.begin(), order.end());
  const auto bound = [&](int j) {
    return static_cast<std::size_t>(static_cast<unsigned long long>(j) * count /
                                    static_cast<unsigned long long>(n));
  };
  std::vector<std::size_t> shard;
  for (std::size_t p = bound(k - 1); p < bound(k); ++p) shard.push_back(order[p].second);
  std::sort(shard.begin(), shard.end());
  return runs.subset(std::move(shard));
}

// ---- RunTable -------------------------------------------------------------------------------

namespace {

class HeldRuns final : public RunTable::Source {
 public:
  explicit HeldRuns(std::vector<RunSpec> runs) : runs_(std::move(runs)) {}
  std::size_t size() const override { return runs_.size(); }
  RunSpec run(std::size_t i) const override { return runs_[i]; }
  RunId id(std::size_t i) const override { return runs_[i]; }
  std::string key(std::size_t i) const override { return runs_[i].key; }

 private:
  std::vector<RunSpec> runs_;
};

}  // namespace

RunTable::RunTable(std::vector<RunSpec> runs)
    : source_(std::make_shared<HeldRuns>(std::move(runs))) {}

RunTable RunTable::subset(std::vector<std::size_t> positions) const {
  RunTable t;
  t.source_ = source_;
  if (subset_) {
    for (auto& p : positions) p = (*subset_)[p];
  }
  t.subset_ = std::make_shared<const std::vector<std::size_t>>(std::move(positions));
  return t;
}

}  // namespace ilgm::engine
