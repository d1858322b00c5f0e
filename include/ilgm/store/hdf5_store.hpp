// ilgm/store/hdf5_store.hpp — the runner's RunStore over HDF5 run files (docs/HDF5.md).
//
// is_complete() trusts only a published, valid file with the completion marker (run_status);
// open() streams into runs/<key>.h5.tmp, closed at the run's end and published atomically in
// groups by a RunPublisher (publisher.hpp); failures go to runs/<key>.failed.json.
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
