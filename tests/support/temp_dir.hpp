// tests/support/temp_dir.hpp — a fresh temporary directory per test, removed afterwards.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace ilgm::test {

class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    root_ = std::filesystem::temp_directory_path() /
            ("ilgm_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(root_);
    std::filesystem::create_directories(root_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(root_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  /// root/name as a string.
  std::string path(const std::string& name) const { return (root_ / name).string(); }
  /// Writes `text` to root/name (creating subdirectories) and returns its path.
  std::string write(const std::string& name, const std::string& text) const {
    const auto file = root_ / name;
    std::filesystem::create_directories(file.parent_path());
    std::ofstream(file) << text;
    return file.string();
  }

 private:
  std::filesystem::path root_;
};

}  // namespace ilgm::test
