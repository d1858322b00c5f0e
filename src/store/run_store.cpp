#include "ilgm/store/run_store.hpp"

namespace ilgm::engine {
namespace {

class NullStore final : public RunStore {
 public:
  bool is_complete(const std::string&) override { return false; }
  std::unique_ptr<RunOutput> open(const RunSpec&) override { return std::make_unique<NullOutput>(); }
  void record_failure(const RunSpec&, const std::string&) override {}
  void clear_failure(const RunSpec&) override {}
};

}  // namespace

std::unique_ptr<RunStore> make_null_store() { return std::make_unique<NullStore>(); }

}  // namespace ilgm::engine
