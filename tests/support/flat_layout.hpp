// Results folders as older versions of ilgm wrote them: every file of a run in `runs/` itself
// (the flat layout), which ilgm still reads (ilgm/store/run_file.hpp).
#pragma once

#include <filesystem>
#include <string>

#include "ilgm/store/claims.hpp"
#include "ilgm/store/run_file.hpp"

namespace ilgm::test {

/// Moves the files of run `key` (its file, records and claim) from its subfolder to
/// `runs/<key>.*`, and removes the subfolder once it is empty.
inline void move_to_flat_layout(const std::string& results_dir, const std::string& key) {
  namespace fs = std::filesystem;
  for (const std::string& from : {engine::run_file_path(results_dir, key),
                                 engine::run_record_path(results_dir, key),
                                 engine::run_failure_path(results_dir, key),
                                 engine::run_claim_path(results_dir, key)}) {
    if (fs::exists(fs::symlink_status(from))) {
      fs::rename(from, engine::flat_run_path(from));
    }
  }
  std::error_code ec;
  fs::remove(engine::run_dir(results_dir, key), ec);  // fails, as it should, while not empty
}

}  // namespace ilgm::test
