// libFuzzer target: the completeness check of a run file, ilgm::engine::run_status(), and the
// completion record parser, ilgm::engine::parse_completion_record().
//
// From the input (FuzzedDataProvider): where run K's files lie in a scratch results directory
// (its subfolder runs/01/; runs/ itself, the flat layout of older versions; or a subfolder that
// is a symbolic link to a folder holding them), what lies at each name (K.h5: a regular file,
// nothing, a symbolic link or a directory; K.done.json: a regular file, nothing or a link;
// optionally K.failed.json and K.claim), the run file's bytes, and its record: raw bytes, the
// valid record of those bytes, the valid record with one field replaced or removed, or the
// valid record with a few bytes edited. The valid records make the "complete" branch
// reachable; the edits probe its edges.
//
// Asserted, besides no crash, leak or undefined behaviour:
//  * parse_completion_record() on the record text returns or throws RunError, nothing else;
//  * run_status() says complete exactly when the subfolder is not a link, K.h5 and its record
//    are regular files (in either layout) and the
//    record parses, names K, "K.h5" and this format version, and gives the size and SHA-256 of the
//    file's bytes as computed here (sha256_hex over the bytes written, not file_digest); and a
//    record said complete is checked once more field by field with nlohmann::json, so the
//    parser cannot vouch for bytes its JSON does not describe;
//  * the valid record of a regular file is complete;
//  * with the subfolder a link: corrupt, whatever lies behind it; else without K.h5: failed if
//    there is a failure record, else incomplete if there is a claim, else missing; with it:
//    complete or corrupt; a reason unless complete.
//  * HDF5 never sees the bytes: H5Fopen and H5Fis_hdf5, the calls by which ilgm hands a file to
//    libhdf5, are defined below to abort, and the static ilgm_store binds to them.
#include <fuzzer/FuzzedDataProvider.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "ilgm/core/error.hpp"
#include "ilgm/core/hash.hpp"
#include "ilgm/store/run_file.hpp"

namespace {

namespace fs = std::filesystem;
using ilgm::engine::CompletionRecord;
using ilgm::engine::RunState;
using nlohmann::json;

constexpr const char* kKey = "0123456789abcdef";
constexpr std::size_t kRecordLimit = 64 * 1024;  // what run_status reads of a record

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz_run_status: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace

// In place of libhdf5's own (declared without hdf5.h: hid_t is int64_t, htri_t int).
extern "C" std::int64_t H5Fopen(const char* name, unsigned, std::int64_t) {
  fail(std::string("a file was opened with HDF5 (H5Fopen): ") + name);
}
extern "C" int H5Fis_hdf5(const char* name) {
  fail(std::string("a file was handed to HDF5 (H5Fis_hdf5): ") + name);
}

namespace {

struct Scratch {
  fs::path dir;
  fs::path runs;
  Scratch() {
    std::string pattern = (fs::temp_directory_path() / "ilgm-fuzz-status-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) fail("mkdtemp failed");
    dir = pattern;
    runs = dir / "runs";
    fs::create_directory(runs);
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

/// Puts `bytes` at `path` as kind 0 a regular file, 1 nothing, 2 a symbolic link to a regular
/// file holding them, 3 a directory.
void place(const fs::path& path, int kind, std::string_view bytes) {
  switch (kind) {
    case 0:
      write_file(path, bytes);
      break;
    case 1:
      break;
    case 2: {
      const fs::path target = path.string() + ".target";
      write_file(target, bytes);
      fs::create_symlink(target.filename(), path);
      break;
    }
    default:
      fs::create_directory(path);
      break;
  }
}

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

/// A JSON value chosen by the input, for replacing one field of a record.
json fuzzed_value(FuzzedDataProvider& fdp, const json& valid) {
  switch (fdp.ConsumeIntegralInRange<int>(0, 8)) {
    case 0:
      return fdp.ConsumeRandomLengthString(80);
    case 1:
      return fdp.ConsumeIntegral<std::int64_t>();
    case 2:
      return fdp.ConsumeIntegral<std::uint64_t>();
    case 3:
      return fdp.ConsumeFloatingPoint<double>();
    case 4:
      return fdp.ConsumeBool();
    case 5:
      return nullptr;
    case 6:
      return json::array({valid});
    case 7:  // a near miss: one more, or one character changed
      if (valid.is_number_integer())
        return valid.get<std::int64_t>() + fdp.ConsumeIntegralInRange<int>(-2, 2);
      if (valid.is_string()) {
        std::string s = valid.get<std::string>();
        if (!s.empty())
          s[fdp.ConsumeIntegralInRange<std::size_t>(0, s.size() - 1)] = fdp.ConsumeIntegral<char>();
        return s;
      }
      return valid;
    default:  // the same value as a number of another kind
      if (valid.is_number())
        return valid.get<double>() + fdp.ConsumeFloatingPointInRange<double>(-1, 1);
      return valid;
  }
}

std::string record_text(FuzzedDataProvider& fdp, int mode, const std::string& bytes) {
  CompletionRecord valid{kKey,
                         std::string(kKey) + ".h5",
                         ilgm::engine::kRunFormatVersion,
                         {bytes.size(), ilgm::sha256_hex(bytes)},
                         "2026-12-23T00:00:00.000Z"};
  const std::string text = ilgm::engine::completion_record_text(valid);
  switch (mode) {
    case 0:
      return fdp.ConsumeRemainingBytesAsString();
    case 1:
      return text;
    case 2: {
      json j = json::parse(text);
      static const char* const fields[] = {"format", "record_version", "key",
                                           "file",   "format_version", "bytes",
                                           "sha256", "published"};
      const std::string field = fields[fdp.ConsumeIntegralInRange<int>(0, 7)];
      if (fdp.ConsumeIntegralInRange<int>(0, 9) == 0) {
        j.erase(field);
      } else {
        j[field] = fuzzed_value(fdp, j[field]);
      }
      return dump(j);
    }
    default: {
      std::string edited = text;
      const std::size_t at = fdp.ConsumeIntegralInRange<std::size_t>(0, edited.size());
      const std::size_t cut = fdp.ConsumeIntegralInRange<std::size_t>(0, edited.size() - at);
      edited.replace(at, cut, fdp.ConsumeRandomLengthString(16));
      return edited;
    }
  }
}

/// The truncated value of a JSON number (the parser's conversion), if it is one.
std::optional<double> number(const json& j, const char* field) {
  const auto it = j.find(field);
  if (it == j.end() || !(it->is_number() || it->is_boolean())) return std::nullopt;
  return std::trunc(it->is_boolean() ? (it->get<bool>() ? 1.0 : 0.0) : it->get<double>());
}

/// Does `text`, read as JSON independently of the parser, vouch for run kKey with `bytes`?
bool vouches(const std::string& text, const std::string& bytes) {
  const json j = json::parse(text, nullptr, false);
  if (!j.is_object()) return false;
  auto string_is = [&](const char* field, const std::string& want) {
    const auto it = j.find(field);
    return it != j.end() && it->is_string() && it->get<std::string>() == want;
  };
  return string_is("format", "ilgm-record") && number(j, "record_version") == 1.0 &&
         string_is("key", kKey) && string_is("file", std::string(kKey) + ".h5") &&
         number(j, "format_version") == static_cast<double>(ilgm::engine::kRunFormatVersion) &&
         number(j, "bytes") == static_cast<double>(bytes.size()) &&
         string_is("sha256", ilgm::sha256_hex(bytes));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Scratch scratch;
  FuzzedDataProvider fdp(data, size);
  const auto layout = fdp.ConsumeIntegral<std::uint16_t>();
  const int file_kind = (layout & 7) < 5 ? 0 : (layout & 7) - 4;  // mostly a regular file
  const int record_kind =
      ((layout >> 3) & 3) < 2 ? 0 : ((layout >> 3) & 3) - 1;  // file, none, link
  const bool failure = (layout >> 5) & 1;
  const bool claim = (layout >> 6) & 1;
  const int mode = (layout >> 7) & 3;
  const bool flat = (layout >> 9) & 1;
  const bool folder_link = ((layout >> 10) & 3) == 3;

  const std::string bytes = fdp.ConsumeRandomLengthString(4096);
  const std::string side = fdp.ConsumeRandomLengthString(256);  // failure record / claim text
  const std::string record = record_text(fdp, mode, bytes);

  const std::string results = scratch.dir.string();
  const fs::path folder = ilgm::engine::run_dir(results, kKey);
  std::error_code ec;
  fs::remove_all(scratch.runs, ec);
  fs::create_directory(scratch.runs);
  if (folder_link) {
    fs::create_directory(scratch.runs / "elsewhere");
    fs::create_directory_symlink("elsewhere", folder);
  } else {
    fs::create_directory(folder);
  }
  // A name of run K's subfolder, or the same name in runs/ itself.
  auto at = [&](const std::string& path) {
    return fs::path(flat ? ilgm::engine::flat_run_path(path) : path);
  };
  const fs::path h5 = at(ilgm::engine::run_file_path(results, kKey));
  const fs::path done = at(ilgm::engine::run_record_path(results, kKey));
  const fs::path failed = at(ilgm::engine::run_failure_path(results, kKey));
  const fs::path claimed = at(ilgm::engine::run_claim_path(results, kKey));
  place(h5, file_kind, bytes);
  place(done, record_kind, record);
  if (failure) write_file(failed, side);
  if (claim) write_file(claimed, side);

  // The parser alone: RunError is its one answer to text that is not a record.
  std::optional<CompletionRecord> parsed;
  try {
    parsed = ilgm::engine::parse_completion_record(record, done.string());
  } catch (const ilgm::RunError&) {
  } catch (const std::exception& e) {
    fail(std::string("parse_completion_record threw other than RunError: ") + e.what());
  }

  ilgm::engine::RunStatus status;
  try {
    status = ilgm::engine::run_status(results, kKey);
  } catch (const std::exception& e) {
    fail(std::string("run_status threw: ") + e.what());
  }

  // ILGM_FUZZ_VERBOSE=1 prints each input's outcome (to see what the seeds reach).
  static const bool verbose = std::getenv("ILGM_FUZZ_VERBOSE") != nullptr;
  if (verbose) {
    std::fprintf(stderr, "file %d record %d mode %d flat %d link %d: %s (%s)\n", file_kind,
                 record_kind, mode, flat, folder_link, ilgm::engine::run_state_name(status.state),
                 status.reason.c_str());
  }
  const bool expected =
      !folder_link && file_kind == 0 && record_kind == 0 && record.size() <= kRecordLimit &&
      parsed &&
      parsed->key == kKey && parsed->file == std::string(kKey) + ".h5" &&
      parsed->format_version == ilgm::engine::kRunFormatVersion &&
      parsed->digest.bytes == bytes.size() && parsed->digest.sha256 == ilgm::sha256_hex(bytes);
  if (status.complete() != expected) {
    fail(std::string("run_status says ") + ilgm::engine::run_state_name(status.state) + " (" +
         status.reason + "), expected " + (expected ? "complete" : "not complete") +
         "; record: " + record);
  }
  if (status.complete() && !vouches(record, bytes)) {
    fail("complete, but the record does not describe the file: " + record);
  }
  if (folder_link) {
    if (status.state != RunState::kCorrupt ||
        status.reason.find("symbolic link") == std::string::npos) {
      fail(std::string("a subfolder that is a link: ") +
           ilgm::engine::run_state_name(status.state) + " (" + status.reason +
           "), expected corrupt");
    }
    return 0;
  }
  if (mode == 1 && file_kind == 0 && record_kind == 0 && !status.complete()) {
    fail("the valid record of a regular file is not complete: " + status.reason);
  }
  if (status.complete() != status.reason.empty()) {
    fail("a reason for a complete run, or none for another: '" + status.reason + "'");
  }
  const RunState want_without = failure ? RunState::kFailed
                                : claim ? RunState::kIncomplete
                                        : RunState::kMissing;
  if (file_kind == 1 && status.state != want_without) {
    fail(std::string("without a run file: ") + ilgm::engine::run_state_name(status.state) +
         ", expected " + ilgm::engine::run_state_name(want_without));
  }
  if (file_kind != 1 && status.state != RunState::kComplete && status.state != RunState::kCorrupt) {
    fail(std::string("a run file that is neither complete nor corrupt: ") +
         ilgm::engine::run_state_name(status.state));
  }
  return 0;
}
