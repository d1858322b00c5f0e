// ilgm/store/hdf5_store.hpp — the runner's RunStore over HDF5 run files (docs/HDF5.md).
//
// is_complete() trusts only a published file whose bytes match its completion record
// (run_status); claim() takes runs/<ab>/<key>.claim (claims.hpp) and keeps it renewed; open()
// streams into the process's private directory, closed at the run's end and published
// atomically with its completion record, in groups (publish()); failures go to
// runs/<ab>/<key>.failed.json.
#pragma once

#include <memory>
#include <string>

#include "ilgm/sweep/run_spec.hpp"
#include "ilgm/store/run_store.hpp"

namespace ilgm::engine {

std::unique_ptr<RunStore> make_hdf5_store(const std::string& results_dir,
                                          const std::string& sweep_name,
                                          const OutputSettings& output);

}  // namespace ilgm::engine
