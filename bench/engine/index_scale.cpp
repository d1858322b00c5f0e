// `bench_engine_index_scale DIR`: what build_index() itself costs on a results directory, apart
// from reading its manifest (whose run list it is given): wall and CPU time of the call, and
// the growth of the process's peak resident memory during it. The peak is measured from the
// memory resident before the call: after the manifest is read its parser's memory is handed
// back (malloc_trim) and the kernel's high-water mark reset (/proc/self/clear_refs, "5").
#include <malloc.h>

#include <chrono>
#include <ctime>
#include <fstream>
#include <iostream>
#include <string>

#include "ilgm/store/index.hpp"
#include "ilgm/sweep/manifest.hpp"

namespace {

/// A field of /proc/self/status in kB ("VmRSS", "VmHWM").
long status_kb(const std::string& field) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(field + ":", 0) == 0) return std::stol(line.substr(field.size() + 1));
  }
  return -1;
}

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: bench_engine_index_scale DIR\n";
    return 2;
  }
  const ilgm::engine::Manifest manifest = ilgm::engine::read_manifest(argv[1]);
  ilgm::engine::IndexOptions options;
  options.sweep_name = manifest.sweep.name;
  options.axes = manifest.sweep.axes;
  malloc_trim(0);
  std::ofstream("/proc/self/clear_refs") << "5";
  const long before = status_kb("VmRSS");
  const double cpu = cpu_seconds();
  const auto start = std::chrono::steady_clock::now();
  const auto report = ilgm::engine::build_index(argv[1], manifest.sweep.runs, options);
  const std::chrono::duration<double> wall = std::chrono::steady_clock::now() - start;
  std::cout << "build_index of " << report.runs << " runs (" << report.complete
            << " complete): wall " << wall.count() << " s, CPU " << cpu_seconds() - cpu
            << " s, peak RSS " << before / 1024.0 << " MiB before the call, "
            << (status_kb("VmHWM") - before) / 1024.0 << " MiB more during it\n";
  return 0;
}
