// libFuzzer target: arbitrary bytes as a sweep file for ilgm::engine::load_sweep().
//
// The input is the sweep file; a line "#%base" splits off the rest as "base.toml" beside it (so
// base chains and cycles are reached), and each line "#%set KEY=VALUE" of the sweep part is
// passed as a --set override (both are TOML comments, so the sweep part stays a sweep file).
//
// Asserted: load_sweep either returns a sweep or throws ilgm::InputError (its documented error
// for every bad input). Any other exception (InternalError: a broken invariant) aborts, and so
// do the sanitizers (address, leak, undefined) and libFuzzer's -timeout and -rss_limit_mb (a
// hang or a huge expansion the loader should have refused). A loaded sweep must be what
// sweep.hpp promises: 1..max_runs runs, a sweep name that is safe as a directory name, each
// key the 16 hex digits of its identity and replicate, no key twice, shards that partition
// the runs, and a written sweep file (Sweep::expanded) that loads to the same runs.
//
// The loader runs with SweepLimits{1000} rather than its default of 1,000,000 runs: under the
// sanitizers and coverage one configuration takes about 2 ms to expand (its canonical JSON
// dominates), so inputs at the default limit would take minutes each and the fuzzer would
// report timeouts instead of bugs. The limit checks are the same code at any limit.
#include <unistd.h>

#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <unordered_set>
#include <vector>

#include "ilgm/core/config.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/sweep/sweep.hpp"

namespace {

namespace fs = std::filesystem;

constexpr ilgm::engine::SweepLimits kLimits{1000};
constexpr std::size_t kMaxOverrides = 4;

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz_sweep_file: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

/// One scratch directory per process (libFuzzer forks none; -jobs/-workers get their own),
/// removed at exit.
struct Scratch {
  fs::path dir;
  Scratch() {
    std::string pattern = (fs::temp_directory_path() / "ilgm-fuzz-sweep-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) fail("mkdtemp failed");
    dir = pattern;
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

void write_file(const fs::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) fail("cannot write " + path.string());
}

bool safe_name(const std::string& name) {
  if (name.empty() || name == "." || name == "..") return false;
  for (unsigned char c : name) {
    if (!(std::isalnum(c) || c == '_' || c == '-' || c == '.')) return false;
  }
  return true;
}

bool hex16(const std::string& key) {
  if (key.size() != 16) return false;
  for (char c : key) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

void check_sweep(const ilgm::engine::Sweep& sweep) {
  using namespace ilgm::engine;
  if (sweep.runs.empty()) fail("a sweep without runs was accepted");
  if (sweep.runs.size() > kLimits.max_runs) fail("more runs than SweepLimits::max_runs");
  if (!safe_name(sweep.name)) fail("unsafe sweep name '" + sweep.name + "' was accepted");
  std::unordered_set<std::string> keys;
  for (std::size_t i = 0; i < sweep.runs.size(); ++i) {
    const RunSpec& run = sweep.runs[i];
    if (!hex16(run.key)) fail("run key '" + run.key + "' is not 16 hex digits");
    if (!keys.insert(run.key).second) fail("run key " + run.key + " twice");
    // Recomputing every identity would dominate large sweeps: the first runs suffice.
    if (i < 64 && run.key != run_key(ilgm::identity_json(run.config), run.replicate)) {
      fail("run key " + run.key + " is not the key of its identity and replicate");
    }
  }
  std::size_t total = 0;
  for (int k = 1; k <= 3; ++k) total += shard_runs(sweep.runs, k, 3).size();
  if (total != sweep.runs.size()) fail("shards do not partition the runs");
}

/// The written sweep file (Sweep::expanded) must load to the same runs: a results folder is
/// resumed from it alone (docs/SWEEPS.md, "The written sweep file").
void check_expanded(const ilgm::engine::Sweep& sweep, const fs::path& path) {
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  write_file(path, sweep.expanded);
  ilgm::engine::Sweep again;
  try {
    again = ilgm::engine::load_sweep(path, {}, kLimits);
  } catch (const ilgm::InputError& e) {
    fail(std::string("the expanded sweep does not load: ") + e.what() + "\n" + sweep.expanded);
  }
  if (again.runs.size() != sweep.runs.size()) fail("the expanded sweep has other runs");
  for (std::size_t i = 0; i < sweep.runs.size(); ++i) {
    if (again.runs[i].key != sweep.runs[i].key || again.runs[i].seed != sweep.runs[i].seed ||
        again.runs[i].config_json != sweep.runs[i].config_json) {
      fail("run " + sweep.runs[i].key + " differs in the expanded sweep");
    }
  }
  if (again.expanded != sweep.expanded) fail("the expanded sweep is not a fixed point");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Scratch scratch;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  constexpr std::string_view kBaseMarker = "\n#%base\n";
  const std::size_t split = input.find(kBaseMarker);
  const std::string_view sweep_text = input.substr(0, split);

  std::vector<std::string> overrides;
  for (std::size_t pos = 0; pos < sweep_text.size() && overrides.size() < kMaxOverrides;) {
    std::size_t end = sweep_text.find('\n', pos);
    if (end == std::string_view::npos) end = sweep_text.size();
    const std::string_view line = sweep_text.substr(pos, end - pos);
    if (line.substr(0, 6) == "#%set ") overrides.emplace_back(line.substr(6));
    pos = end + 1;
  }

  const fs::path sweep_path = scratch.dir / "fuzz.toml";
  const fs::path base_path = scratch.dir / "base.toml";
  write_file(sweep_path, sweep_text);
  std::error_code ec;
  if (split != std::string_view::npos) {
    write_file(base_path, input.substr(split + kBaseMarker.size()));
  } else {
    fs::remove(base_path, ec);
  }

  // ILGM_FUZZ_VERBOSE=1 prints each input's outcome (to see what the seeds reach).
  static const bool verbose = std::getenv("ILGM_FUZZ_VERBOSE") != nullptr;
  try {
    const ilgm::engine::Sweep sweep = ilgm::engine::load_sweep(sweep_path, overrides, kLimits);
    check_sweep(sweep);
    check_expanded(sweep, scratch.dir / "expanded" / "sweep.toml");
    if (verbose) std::fprintf(stderr, "loaded: %zu runs\n", sweep.runs.size());
  } catch (const ilgm::InputError& e) {
    // The documented answer to bad input.
    if (verbose) std::fprintf(stderr, "InputError: %s\n", e.what());
  } catch (const ilgm::InternalError& e) {
    fail(std::string("InternalError (a broken invariant): ") + e.what());
  } catch (const std::exception& e) {
    fail(std::string("undocumented exception: ") + e.what());
  }
  return 0;
}
