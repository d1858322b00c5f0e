// Cost of the HDF5 results: writing one SE1b-sized run file (10000 attempts: 20 blocks, 11 test
// points and weight snapshots of W_AH [36x1], W_AV [10x1], W_AR [726x1], W_HR [726x36],
// W_VR [726x10], the per-attempt table, 16 postures), checking and hashing it, and indexing a
// sweep. Files go to the system temporary directory (same disk as the repository here).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "ilgm/core/config.hpp"
#include "ilgm/core/hash.hpp"
#include "ilgm/core/rng.hpp"
#include "ilgm/store/index.hpp"
#include "ilgm/store/run_file.hpp"

namespace {

namespace fs = std::filesystem;
using namespace ilgm;

/// The records of one run, with weights that evolve like the learner's (uniform rows, then one
/// reward-weighted Hebbian update per attempt), so compression sees realistic data.
struct Records {
  engine::RunSpec spec;
  std::vector<learn::BlockStats> blocks;
  std::vector<learn::TestPoint> tests;
  std::vector<learn::WeightSnapshot> snapshots;
  std::vector<learn::AttemptRecord> attempts;
  std::vector<learn::PostureSample> postures;
};

Eigen::MatrixXd uniform_rows(Eigen::Index post, Eigen::Index pre) {
  return Eigen::MatrixXd::Constant(post, pre, 1.0 / std::sqrt(static_cast<double>(pre)));
}

Records make_records(std::int64_t replicate, bool with_attempts, const std::string& name = "SE1b") {
  Config c = preset(name);
  c.record_attempts = with_attempts;
  Records r;
  r.spec.config = c;
  r.spec.config_json = canonical_json(c);
  r.spec.config_hash = sha256_u64(r.spec.config_json);
  r.spec.replicate = replicate;
  r.spec.key = sha256_hex(r.spec.config_json + std::to_string(replicate)).substr(0, 20);
  r.spec.seed = derive_seed({1, r.spec.config_hash, static_cast<std::uint64_t>(replicate)});

  const Eigen::Index A = 1, V = c.virtual_finger_code_len;
  const Eigen::Index H = c.hand_locMER_code_len * c.hand_locPAR_code_len * c.hand_locRAD_code_len;
  // No R layer with automatic hand orientation (SE1a): its matrices are empty and not written.
  const Eigen::Index R =
      c.auto_hand_orientation
          ? 0
          : c.hand_rotBANK_code_len * c.hand_rotPITCH_code_len * c.hand_rotHEADING_code_len;
  learn::WeightSnapshot w;
  w.W_AH = uniform_rows(H, A);
  w.W_AV = uniform_rows(V, A);
  w.W_AR = uniform_rows(R, A);
  w.W_HR = uniform_rows(R, H);
  w.W_VR = uniform_rows(R, V);
  Rng rng(r.spec.seed);
  learn::BlockStats block;
  for (std::int64_t a = 0; a <= c.MAXBABBLE; ++a) {
    if (a % c.snapshot_every == 0) {
      w.attempt = a;
      r.snapshots.push_back(w);
      learn::TestPoint t;
      t.attempt = a;
      t.trials = c.test_attempts;
      t.successes = rng.uniform_int(static_cast<std::uint32_t>(t.trials));
      t.success_rate = static_cast<double>(t.successes) / static_cast<double>(t.trials);
      t.mean_E = rng.uniform(0, 2);
      learn::ConditionResult one;  // SE1a and SE1b test one condition; the writer needs its row
      one.trials = t.trials;
      one.successes = t.successes;
      one.success_rate = t.success_rate;
      one.mean_E = t.mean_E;
      t.conditions.push_back(one);
      r.tests.push_back(t);
    }
    if (a == c.MAXBABBLE) break;
    learn::AttemptRecord rec;
    rec.attempt = a;
    rec.h_unit = static_cast<std::int32_t>(rng.uniform_int(static_cast<std::uint32_t>(H)));
    rec.v_unit = static_cast<std::int32_t>(rng.uniform_int(static_cast<std::uint32_t>(V)));
    rec.r_unit =
        R > 0 ? static_cast<std::int32_t>(rng.uniform_int(static_cast<std::uint32_t>(R))) : -1;
    const bool success = rng.bernoulli(0.2);
    rec.outcome = success ? sim::Outcome::kSuccess : sim::Outcome::kUnstable;
    rec.E = rng.uniform(0, 2);
    rec.reward = success ? 1.5 - rec.E : c.negReinforcement;
    rec.n_contacts = static_cast<std::int32_t>(rng.uniform_int(6));
    rec.grasp_type = success ? sim::GraspType::kPower : sim::GraspType::kNone;
    if (with_attempts) r.attempts.push_back(rec);
    const double dw = c.eta * rec.reward;
    w.W_AH(rec.h_unit, 0) += dw;
    w.W_AV(rec.v_unit, 0) += dw;
    if (R > 0) {
      w.W_AR(rec.r_unit, 0) += dw;
      w.W_HR(rec.r_unit, rec.h_unit) += dw;
      w.W_VR(rec.r_unit, rec.v_unit) += dw;
    }
    if (a % c.curve_block == 0) {
      block = {};
      block.block = a / c.curve_block;
      block.first_attempt = a;
    }
    ++block.attempts;
    block.successes += success ? 1 : 0;
    if ((a + 1) % c.curve_block == 0 || a + 1 == c.MAXBABBLE) {
      block.success_rate = static_cast<double>(block.successes) / block.attempts;
      block.mean_reward = rng.uniform(-0.1, 1);
      block.mean_E = rng.uniform(0, 2);
      block.grasp_counts[0] = block.successes;
      r.blocks.push_back(block);
    }
  }
  for (int p = 0; p < c.posture_samples; ++p) {
    learn::PostureSample s;
    s.attempt = p;
    for (int j = 0; j < sim::kNumJoints; ++j) s.joints[j] = rng.uniform(-1, 1);
    r.postures.push_back(s);
  }
  return r;
}

std::string write(const std::string& dir, const Records& r, const engine::OutputSettings& out) {
  engine::RunFileWriter writer(dir, r.spec, "bench", out);
  for (std::size_t i = 0; i < r.snapshots.size(); ++i) {
    writer.on_test(r.tests[i]);
    writer.on_snapshot(r.snapshots[i]);
  }
  for (const auto& a : r.attempts) writer.on_attempt(a);
  for (const auto& b : r.blocks) writer.on_block(b);
  for (const auto& p : r.postures) writer.on_posture(p);
  const auto now = std::chrono::system_clock::now();
  writer.finish({now, now, 0.0});
  return writer.path();
}

struct Dir {
  std::string path;
  explicit Dir(const std::string& tag)
      : path((fs::temp_directory_path() / ("ilgm_bench_" + tag)).string()) {
    fs::remove_all(path);
  }
  ~Dir() { fs::remove_all(path); }
};

/// One SE1b run file with the per-attempt table; argument = deflate level.
void BM_WriteSE1bRun(benchmark::State& state) {
  const Records records = make_records(0, true);
  engine::OutputSettings out;
  out.compression = static_cast<int>(state.range(0));
  Dir dir("write");
  std::string path;
  for (auto _ : state) path = write(dir.path, records, out);
  state.counters["file_MB"] = static_cast<double>(fs::file_size(path)) / 1e6;
}
BENCHMARK(BM_WriteSE1bRun)->Arg(0)->Arg(1)->Arg(4)->Arg(9)->Unit(benchmark::kMillisecond);

/// One SE1b run file with the default output (no per-attempt table): what `ilgm run` writes for
/// a preset as it is.
void BM_WriteSE1bRunDefault(benchmark::State& state) {
  const Records records = make_records(0, false);
  Dir dir("write_default");
  std::string path;
  for (auto _ : state) path = write(dir.path, records, {});
  state.counters["file_MB"] = static_cast<double>(fs::file_size(path)) / 1e6;
}
BENCHMARK(BM_WriteSE1bRunDefault)->Unit(benchmark::kMillisecond);

/// One SE1a run file with the default output: the shortest runs (1000 attempts), where the
/// per-file cost weighs most (bench/README.md, "engine: sweeps").
void BM_WriteSE1aRunDefault(benchmark::State& state) {
  const Records records = make_records(0, false, "SE1a");
  Dir dir("write_se1a");
  std::string path;
  for (auto _ : state) path = write(dir.path, records, {});
  state.counters["file_MB"] = static_cast<double>(fs::file_size(path)) / 1e6;
}
BENCHMARK(BM_WriteSE1aRunDefault)->Unit(benchmark::kMillisecond);

/// The same SE1a run file with the per-attempt table (1000 rows) at the default level.
void BM_WriteSE1aRunAttempts(benchmark::State& state) {
  const Records records = make_records(0, true, "SE1a");
  Dir dir("write_se1a_attempts");
  std::string path;
  for (auto _ : state) path = write(dir.path, records, {});
  state.counters["file_MB"] = static_cast<double>(fs::file_size(path)) / 1e6;
}
BENCHMARK(BM_WriteSE1aRunAttempts)->Unit(benchmark::kMillisecond);

/// The resume check of one complete run (its completion record against the file's bytes).
void BM_RunStatus(benchmark::State& state) {
  Dir dir("status");
  const Records records = make_records(0, true);
  write(dir.path, records, {});
  for (auto _ : state) {
    benchmark::DoNotOptimize(engine::run_status(dir.path, records.spec.key).state);
  }
}
BENCHMARK(BM_RunStatus)->Unit(benchmark::kMicrosecond);

/// `ilgm hash` of one SE1b run file.
void BM_HashRunFile(benchmark::State& state) {
  Dir dir("hash");
  const std::string path = write(dir.path, make_records(0, true), {});
  for (auto _ : state) benchmark::DoNotOptimize(engine::dataset_hashes(path).size());
}
BENCHMARK(BM_HashRunFile)->Unit(benchmark::kMillisecond);

/// index.h5 + summary.csv of N complete SE1b runs (10 configurations x N/10 seeds, no weights).
void BM_BuildIndex(benchmark::State& state) {
  Dir dir("index");
  engine::OutputSettings out;
  out.write_weights = false;
  std::vector<engine::RunSpec> runs;
  for (std::int64_t i = 0; i < state.range(0); ++i) {
    Records r = make_records(i / 10, false);
    r.spec.config.Randomness = 0.5 + 0.05 * static_cast<double>(i % 10);
    r.spec.config_json = canonical_json(r.spec.config);
    r.spec.config_hash = sha256_u64(r.spec.config_json);
    r.spec.key = sha256_hex(r.spec.config_json + std::to_string(i / 10)).substr(0, 20);
    r.spec.varied = {{"Randomness", r.spec.config.Randomness}};
    write(dir.path, r, out);
    runs.push_back(r.spec);
  }
  for (auto _ : state) benchmark::DoNotOptimize(engine::build_index(dir.path, runs).complete);
}
BENCHMARK(BM_BuildIndex)->Arg(100)->Unit(benchmark::kMillisecond);

}  // namespace
