// `ilgm hash FILE...`: content hash of every dataset of HDF5 files, to compare runs bit for bit
// (across thread counts, shards, machines). Provenance (times, host, build) is left out.
#include <iostream>

#include "cli.hpp"
#include "commands.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/store/run_file.hpp"

namespace ilgm::app {

int cmd_hash(const Args& args) {
  std::vector<std::string> files;
  CommandLine line(
      "hash",
      "usage: ilgm hash FILE...\n"
      "Prints '<sha256>  <file>:<dataset>' for every dataset of each HDF5 file, and\n"
      "'<sha256>  <file>:<object>@attrs' for the attributes of each object, sorted by\n"
      "path. The hash covers datatype, shape and data bytes; /provenance and the\n"
      "root attribute 'sweep' are left out, so two runs are bit-identical exactly\n"
      "when their lines agree (e.g. diff <(ilgm hash a.h5 | cut -d' ' -f1) ...).\n");
  line.add_positionals("FILE", files);
  if (!line.parse(args)) return 0;
  if (files.empty()) throw InputError("no file given (usage: ilgm hash FILE...)");
  for (const auto& file : files) {
    for (const auto& [dataset, hash] : engine::dataset_hashes(file)) {
      std::cout << hash << "  " << file << ':' << dataset << '\n';
    }
  }
  return 0;
}

}  // namespace ilgm::app
