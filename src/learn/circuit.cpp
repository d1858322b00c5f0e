#include "ilgm/learn/circuit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "ilgm/core/error.hpp"

namespace ilgm::learn {

namespace {

double centre(double a, double b) { return 0.5 * (a + b); }

/// W·a for a sparse code: the column itself when a is a unit one-hot code (no copy), else the
/// weighted sum of the columns of a's nonzero units, written into `buffer`.
const double* drive_of(const Eigen::MatrixXd& W, const SparseCode& a, Eigen::VectorXd& buffer) {
  if (a.units.size() == 1 && a.values[0] == 1.0) return W.col(a.units[0]).data();
  auto out = buffer.head(W.rows());
  out.setZero();
  for (std::size_t k = 0; k < a.units.size(); ++k) out.noalias() += a.values[k] * W.col(a.units[k]);
  return out.data();
}

}  // namespace

CircuitModel build_circuit_model(const Config& c) {
  CircuitModel m;
  m.conditions = build_conditions(c);

  const double mer0 = deg_to_rad(c.hand_locMER_range_deg[0]);
  const double mer1 = deg_to_rad(c.hand_locMER_range_deg[1]);
  const double par0 = deg_to_rad(c.hand_locPAR_range_deg[0]);
  const double par1 = deg_to_rad(c.hand_locPAR_range_deg[1]);
  m.H = GridLayer({evenly_spaced(c.hand_locMER_code_len, mer0, mer1, centre(mer0, mer1)),
                   evenly_spaced(c.hand_locPAR_code_len, par0, par1, centre(par0, par1)),
                   evenly_spaced(c.hand_locRAD_code_len, c.hand_locRAD_range[0],
                                 c.hand_locRAD_range[1], c.hand_locRAD_single)});
  m.V = GridLayer({evenly_spaced(c.virtual_finger_code_len, 0.0, 1.0, 0.5)});

  m.has_R = !c.auto_hand_orientation;
  if (m.has_R) {
    const double b0 = deg_to_rad(c.hand_rotBANK_range_deg[0]);
    const double b1 = deg_to_rad(c.hand_rotBANK_range_deg[1]);
    const double p0 = deg_to_rad(c.hand_rotPITCH_range_deg[0]);
    const double p1 = deg_to_rad(c.hand_rotPITCH_range_deg[1]);
    const double h0 = deg_to_rad(c.hand_rotHEADING_range_deg[0]);
    const double h1 = deg_to_rad(c.hand_rotHEADING_range_deg[1]);
    m.R = GridLayer({evenly_spaced(c.hand_rotBANK_code_len, b0, b1, centre(b0, b1)),
                     evenly_spaced(c.hand_rotPITCH_code_len, p0, p1, centre(p0, p1)),
                     evenly_spaced(c.hand_rotHEADING_code_len, h0, h1, 0.0)});
    for (int d = 0; d < 3; ++d) {
      m.ball_profile[d].resize(static_cast<std::size_t>(m.R.length(d)));
      for (int k = 0; k < m.R.length(d); ++k) {
        m.ball_profile[d][k] = std::exp(-double(k) * double(k) / (2.0 * c.rot_gaussian_var));
      }
    }
  }
  m.use_VR = c.use_VR;
  m.alpha = c.Randomness;
  m.sampler = config_choice<Sampler>(
      "sampler", c.sampler, {{"categorical", Sampler::kCategorical}, {"firing", Sampler::kFiring}});
  m.firing_max_tries = static_cast<int>(c.firing_max_tries);
  m.init_fan_out = config_choice<bool>("initial_weights", c.initial_weights,
                                       {{"fan_out", true}, {"fan_in", false}});
  m.rot_gaussian_var = c.rot_gaussian_var;
  const double per_rotate = c.eta / static_cast<double>(std::max<std::int64_t>(1, c.MAXROTATE));
  m.eta.AH = per_rotate * c.eta_AH_factor;
  m.eta.AV = per_rotate;
  m.eta.AR = m.eta.HR = m.eta.VR = c.eta;
  m.reach_fail_reward = c.reach_fail_factor * c.negReinforcement;
  return m;
}

CircuitWeights initial_weights(const CircuitModel& m) {
  auto uniform_rows = [&m](int post, int pre) {
    Eigen::MatrixXd W(post, pre);
    const int n = m.init_fan_out ? post : pre;
    W.setConstant(n > 0 ? 1.0 / std::sqrt(static_cast<double>(n)) : 0.0);
    return W;
  };
  const int A = m.A_size(), H = m.H.size(), V = m.V.size(), R = m.R.size();
  CircuitWeights w;
  w.W_AH = uniform_rows(H, A);
  w.W_AV = uniform_rows(V, A);
  w.W_AR = uniform_rows(R, A);
  w.W_HR = uniform_rows(R, H);
  w.W_VR = uniform_rows(R, V);
  return w;
}

CircuitBuffers::CircuitBuffers(const CircuitModel& m) {
  const int H = m.H.size(), V = m.V.size(), R = m.R.size();
  p_H.setZero(H);
  p_V.setZero(V);
  p_R.setZero(R);
  y_R.setZero(R);
  drive.setZero(std::max({H, V, R}));
  fired.reserve(static_cast<std::size_t>(std::max({H, V, R})));
  for (int d = 0; d < 3; ++d) ball_axis[d].resize(static_cast<std::size_t>(m.R.length(d)));
}

bool rectified_normalize(const double* x, int n, double* out) {
  Eigen::Map<const Eigen::ArrayXd> in(x, n);
  Eigen::Map<Eigen::ArrayXd> result(out, n);
  result = in.max(0.0);
  const double total = result.sum();
  if (!(total > 0.0)) {
    result.setConstant(1.0 / n);
    return false;
  }
  result *= 1.0 / total;
  return true;
}

void hand_position_distribution(const CircuitModel& m, const CircuitWeights& w, const SparseCode& a,
                                CircuitBuffers& b) {
  const double* x = drive_of(w.W_AH, a, b.drive);
  rectified_normalize(x, m.H.size(), b.p_H.data());
}

void virtual_finger_distribution(const CircuitModel& m, const CircuitWeights& w,
                                 const SparseCode& a, CircuitBuffers& b) {
  const double* x = drive_of(w.W_AV, a, b.drive);
  rectified_normalize(x, m.V.size(), b.p_V.data());
}

void wrist_rotation_distribution(const CircuitModel& m, const CircuitWeights& w,
                                 const SparseCode& a, int h_unit, int v_unit, CircuitBuffers& b) {
  ILGM_DEMAND(m.has_R, "wrist rotation asked of a circuit without R");
  const int n = m.R.size();
  // N(x) ⊙ N(y) ⊙ N(z) is proportional to x⁺ ⊙ y⁺ ⊙ z⁺ (the normalizers are common factors),
  // and a factor whose entries are all <= 0 is uniform, i.e. a constant factor; the outer N
  // then removes every constant. So the rectified product is normalized once.
  const double* ar_data = drive_of(w.W_AR, a, b.drive);
  Eigen::Map<const Eigen::ArrayXd> ar(ar_data, n), hr(w.W_HR.col(h_unit).data(), n);
  Eigen::Map<Eigen::ArrayXd> p(b.p_R.data(), n);
  // Fast path: the rectified product. If its total is positive, every factor has a positive
  // entry, so none falls back to uniform and the result is exact.
  if (m.use_VR) {
    Eigen::Map<const Eigen::ArrayXd> vr(w.W_VR.col(v_unit).data(), n);
    p = ar.max(0.0) * hr.max(0.0) * vr.max(0.0);
  } else {
    p = ar.max(0.0) * hr.max(0.0);
  }
  double total = p.sum();
  if (!(total > 0.0)) {
    // Slow path: factors whose entries are all <= 0 are uniform, i.e. constant factors.
    const bool use_ar = ar.maxCoeff() > 0.0, use_hr = hr.maxCoeff() > 0.0;
    bool use_vr = false;
    if (m.use_VR) use_vr = w.W_VR.col(v_unit).maxCoeff() > 0.0;
    p.setOnes();
    if (use_ar) p *= ar.max(0.0);
    if (use_hr) p *= hr.max(0.0);
    if (use_vr) p *= w.W_VR.col(v_unit).array().max(0.0);
    total = p.sum();
  }
  if (!(total > 0.0)) {
    p.setConstant(1.0 / n);  // disjoint supports: nothing left, pick uniformly
  } else {
    p *= 1.0 / total;
  }
}

int sample_unit(const double* p, int n, Sampler sampler, int firing_max_tries, Rng& rng,
                std::vector<int>& scratch) {
  if (sampler == Sampler::kCategorical) {
    const double u = rng.uniform01();
    double cumulative = 0.0;
    int last_positive = 0;
    for (int i = 0; i < n; ++i) {
      if (p[i] > 0.0) {
        cumulative += p[i];
        last_positive = i;
        if (u < cumulative) return i;
      }
    }
    return last_positive;  // rounding left Σp a hair below u
  }
  double max_p = 0.0;
  for (int i = 0; i < n; ++i) max_p = std::max(max_p, p[i]);
  if (max_p > 0.0) {
    for (int round = 0; round < firing_max_tries; ++round) {
      scratch.clear();
      for (int i = 0; i < n; ++i) {
        if (p[i] > 0.0 && rng.uniform01() < p[i] / max_p) scratch.push_back(i);
      }
      if (!scratch.empty()) {
        return scratch[rng.uniform_int(static_cast<std::uint32_t>(scratch.size()))];
      }
    }
  }
  return static_cast<int>(rng.uniform_int(static_cast<std::uint32_t>(n)));
}

int pick_unit(const double* p, int n, double alpha, Sampler sampler, int firing_max_tries, Rng& rng,
              std::vector<int>& scratch) {
  if (alpha >= 1.0 || (alpha > 0.0 && rng.uniform01() < alpha)) {
    return static_cast<int>(rng.uniform_int(static_cast<std::uint32_t>(n)));
  }
  return sample_unit(p, n, sampler, firing_max_tries, rng, scratch);
}

void wrist_output_code(const CircuitModel& m, int r_unit, CircuitBuffers& b, Eigen::VectorXd& y) {
  ILGM_DEMAND(m.has_R, "wrist output code asked of a circuit without R");
  // exp(−D²/(2G)) = Π_d exp(−(i_d − c_d)²/(2G)): separable, and so is its sum.
  const auto c = m.R.coords(r_unit);
  std::array<double, 3> sums{};
  for (int d = 0; d < 3; ++d) {
    auto& e = b.ball_axis[d];
    double s = 0.0;
    for (int i = 0; i < m.R.length(d); ++i) {
      e[i] = m.ball_profile[d][std::abs(i - c[d])];
      s += e[i];
    }
    sums[d] = s;
  }
  const double inv = 1.0 / (sums[0] * sums[1] * sums[2]);
  const auto &e0 = b.ball_axis[0], &e1 = b.ball_axis[1], &e2 = b.ball_axis[2];
  const int n1 = m.R.length(1), n2 = m.R.length(2);
  double* out = y.data();
  for (int i0 = 0; i0 < m.R.length(0); ++i0) {
    for (int i1 = 0; i1 < n1; ++i1) {
      const double f = e0[i0] * e1[i1] * inv;
      for (int i2 = 0; i2 < n2; ++i2) *out++ = f * e2[i2];
    }
  }
}

sim::HandPositionPlan hand_position_plan(const CircuitModel& m, int h_unit) {
  const auto c = m.H.coords(h_unit);
  sim::HandPositionPlan plan;
  plan.azimuth_rad = m.H.axis(0)[c[0]];
  plan.elevation_rad = m.H.axis(1)[c[1]];
  plan.radius_mu = m.H.axis(2)[c[2]];
  return plan;
}

sim::WristPlan wrist_plan(const CircuitModel& m, int r_unit) {
  const auto c = m.R.coords(r_unit);
  sim::WristPlan plan;
  plan.bank_rad = m.R.axis(0)[c[0]];
  plan.pitch_rad = m.R.axis(1)[c[1]];
  plan.heading_rad = m.R.axis(2)[c[2]];
  return plan;
}

double virtual_finger_value(const CircuitModel& m, int v_unit) { return m.V.axis(0)[v_unit]; }

namespace {

/// True when every entry is finite: Σ 0·x_j is 0 for finite entries and NaN as soon as one is
/// inf or NaN; unlike allFinite() this vectorizes.
bool finite_entries(const Eigen::Ref<const Eigen::VectorXd>& x) {
  return (x.array() * 0.0).sum() == 0.0;
}

/// Row `post` of W += (eta · r) · a (a sparse over W's columns) for each r of rewards[0..count),
/// in that order. Returns false on a non-finite result.
bool add_to_row(Eigen::MatrixXd& W, int post, double eta, const double* rewards, std::size_t count,
                const SparseCode& a) {
  bool finite = true;
  for (std::size_t k = 0; k < a.units.size(); ++k) {
    double& w = W(post, a.units[k]);
    for (std::size_t j = 0; j < count; ++j) w += (eta * rewards[j]) * a.values[k];
    finite = finite && std::isfinite(w);
  }
  return finite;
}

/// x += c_j · y for each c_j of coefs[0..count), in that order, with x and y of length n.
/// Each x_i stays in a register through its `count` additions (the order of additions per x_i,
/// so its bits, as `count` separate axpys); a grasp with its re-enclosures is 30 of them.
void repeated_axpy(double* x, const double* y, Eigen::Index n, const double* coefs,
                   std::size_t count) {
  // Four independent sums per pass: enough to hide the adds' latency, few enough to stay in
  // registers over all `count` coefficients.
  Eigen::Index i = 0;
  for (; i + 4 <= n; i += 4) {
    double x0 = x[i], x1 = x[i + 1], x2 = x[i + 2], x3 = x[i + 3];
    const double y0 = y[i], y1 = y[i + 1], y2 = y[i + 2], y3 = y[i + 3];
    for (std::size_t j = 0; j < count; ++j) {
      const double c = coefs[j];
      x0 += c * y0;
      x1 += c * y1;
      x2 += c * y2;
      x3 += c * y3;
    }
    x[i] = x0;
    x[i + 1] = x1;
    x[i + 2] = x2;
    x[i + 3] = x3;
  }
  for (; i < n; ++i) {
    double xi = x[i];
    for (std::size_t j = 0; j < count; ++j) xi += coefs[j] * y[i];
    x[i] = xi;
  }
}

}  // namespace

bool learn_grasp(const CircuitModel& m, const SparseCode& a, int h_unit, int v_unit,
                 const Eigen::VectorXd& y_R, double rs, CircuitWeights& w) {
  return learn_grasp_repeated(m, a, h_unit, v_unit, y_R, &rs, 1, w);
}

// Every weight changes by a sum of per-reward terms, added in reward order; the loops run over
// weights outside and rewards inside, which leaves each weight's sequence of additions (so its
// bits) as `count` separate steps would.
bool learn_grasp_repeated(const CircuitModel& m, const SparseCode& a, int h_unit, int v_unit,
                          const Eigen::VectorXd& y_R, const double* rewards, std::size_t count,
                          CircuitWeights& w) {
  // A→H and A→V: post code one-hot, so ΔW = η·rs·e_post ⊗ a touches one row.
  bool finite = add_to_row(w.W_AH, h_unit, m.eta.AH, rewards, count, a);
  finite = add_to_row(w.W_AV, v_unit, m.eta.AV, rewards, count, a) && finite;
  if (!m.has_R) return finite;
  // A→R, H→R, V→R: post code y_R, pre codes a (sparse), h and v (one-hot): column axpys.
  const Eigen::Index n = y_R.size();
  thread_local std::vector<double> coefs;
  coefs.resize(count);
  auto update_column = [&](Eigen::MatrixXd& W, int column) {
    repeated_axpy(W.col(column).data(), y_R.data(), n, coefs.data(), count);
    return finite_entries(W.col(column));
  };
  for (std::size_t k = 0; k < a.units.size(); ++k) {
    for (std::size_t j = 0; j < count; ++j) coefs[j] = m.eta.AR * rewards[j] * a.values[k];
    finite = update_column(w.W_AR, a.units[k]) && finite;
  }
  for (std::size_t j = 0; j < count; ++j) coefs[j] = m.eta.HR * rewards[j];
  finite = update_column(w.W_HR, h_unit) && finite;
  if (m.use_VR) {
    for (std::size_t j = 0; j < count; ++j) coefs[j] = m.eta.VR * rewards[j];
    finite = update_column(w.W_VR, v_unit) && finite;
  }
  return finite;
}

bool learn_reach_failure(const CircuitModel& m, const SparseCode& a, int h_unit,
                         CircuitWeights& w) {
  const double rs = m.reach_fail_reward;
  return add_to_row(w.W_AH, h_unit, m.eta.AH, &rs, 1, a);
}

namespace {

/// The mode (lowest index of the largest entry) of p over `layer` and the mean of each decoded
/// dimension under p.
struct LayerSummary {
  int mode = 0;
  double mode_p = 0.0;
  std::array<double, 3> mean{0.0, 0.0, 0.0};
};

LayerSummary summarize(const GridLayer& layer, const Eigen::VectorXd& p) {
  LayerSummary s;
  for (int u = 0; u < layer.size(); ++u) {
    if (p[u] > s.mode_p) {
      s.mode_p = p[u];
      s.mode = u;
    }
    const auto c = layer.coords(u);
    for (int d = 0; d < 3; ++d) s.mean[d] += p[u] * layer.axis(d)[c[d]];
  }
  return s;
}

}  // namespace

LearnedModes learned_modes(const CircuitModel& m, const CircuitWeights& w, const SparseCode& a,
                           CircuitBuffers& b) {
  LearnedModes out;
  hand_position_distribution(m, w, a, b);
  const LayerSummary h = summarize(m.H, b.p_H);
  out.h_mode = hand_position_plan(m, h.mode);
  out.h_mean = sim::HandPositionPlan{h.mean[0], h.mean[1], h.mean[2]};
  out.h_mode_p = h.mode_p;
  virtual_finger_distribution(m, w, a, b);
  const LayerSummary v = summarize(m.V, b.p_V);
  out.v_mode = virtual_finger_value(m, v.mode);
  out.v_mean = v.mean[0];
  out.v_mode_p = v.mode_p;
  if (!m.has_R) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    out.r_mode = out.r_mean = sim::WristPlan{nan, nan, nan};
    out.r_mode_p = nan;
    return out;
  }
  wrist_rotation_distribution(m, w, a, h.mode, v.mode, b);
  const LayerSummary r = summarize(m.R, b.p_R);
  out.r_mode = wrist_plan(m, r.mode);
  out.r_mean = sim::WristPlan{r.mean[0], r.mean[1], r.mean[2]};
  out.r_mode_p = r.mode_p;
  return out;
}

bool all_finite(const CircuitWeights& w) {
  return w.W_AH.allFinite() && w.W_AV.allFinite() && w.W_AR.allFinite() && w.W_HR.allFinite() &&
         w.W_VR.allFinite();
}

// ---- the memory bound ------------------------------------------------------------------------

namespace {

using u64 = std::uint64_t;
constexpr u64 kSaturated = std::numeric_limits<u64>::max();

u64 mul(u64 a, u64 b) { return (a != 0 && b > kSaturated / a) ? kSaturated : a * b; }
u64 add(u64 a, u64 b) { return a > kSaturated - b ? kSaturated : a + b; }

/// A layer (or the condition grid) and the keys whose values size it.
struct SizedLayer {
  const char* name = "";
  u64 units = 0;
  std::vector<std::pair<const char*, std::int64_t>> keys;  ///< key and its value
};

SizedLayer layer(const char* name, std::vector<std::pair<const char*, std::int64_t>> keys) {
  SizedLayer l{name, 1, std::move(keys)};
  for (const auto& k : l.keys)
    l.units = mul(l.units, static_cast<u64>(std::max<std::int64_t>(k.second, 0)));
  return l;
}

/// The condition grid of build_conditions().
SizedLayer condition_grid(const Config& c) {
  if (c.condition == "tilt") return layer("conditions", {{"tilt_code_len", c.tilt_code_len}});
  if (c.condition == "location") {
    return layer("conditions", {{"obj_locMER_code_len", c.obj_locMER_code_len},
                                {"obj_locPAR_code_len", c.obj_locPAR_code_len},
                                {"obj_locRAD_code_len", c.obj_locRAD_code_len}});
  }
  return layer("conditions", {});
}

/// One term of the estimate: what it is, its bytes, and the layers that size it.
struct Term {
  std::string what;
  u64 bytes = 0;
  std::vector<const SizedLayer*> layers;
};

/// Copies of the weights a learner's run holds at once (see learner_memory_bytes()).
constexpr u64 kWeightCopies = 5;

std::vector<Term> memory_terms(const Config& c, SizedLayer& H, SizedLayer& V, SizedLayer& R,
                               SizedLayer& A, SizedLayer& grid) {
  H = layer("H", {{"hand_locMER_code_len", c.hand_locMER_code_len},
                  {"hand_locPAR_code_len", c.hand_locPAR_code_len},
                  {"hand_locRAD_code_len", c.hand_locRAD_code_len}});
  V = layer("V", {{"virtual_finger_code_len", c.virtual_finger_code_len}});
  if (c.auto_hand_orientation) {
    R = SizedLayer{"R", 0, {}};
  } else {
    R = layer("R", {{"hand_rotBANK_code_len", c.hand_rotBANK_code_len},
                    {"hand_rotPITCH_code_len", c.hand_rotPITCH_code_len},
                    {"hand_rotHEADING_code_len", c.hand_rotHEADING_code_len}});
  }
  grid = condition_grid(c);
  const bool sees = c.affordance_sees_condition && c.condition != "none";
  A = sees ? grid : layer("A", {});
  A.name = "A";
  const u64 d = sizeof(double);
  std::vector<Term> terms;
  auto matrix = [&](const char* name, const SizedLayer& post, const SizedLayer& pre) {
    terms.push_back(Term{std::string(name) + " [" + post.name + " x " + pre.name + " = " +
                             std::to_string(post.units) + " x " + std::to_string(pre.units) + "]",
                         mul(kWeightCopies, mul(d, mul(post.units, pre.units))),
                         {&post, &pre}});
  };
  matrix("W_AH", H, A);
  matrix("W_AV", V, A);
  matrix("W_AR", R, A);
  matrix("W_HR", R, H);
  matrix("W_VR", R, V);
  // CircuitBuffers: p_H, p_V, p_R, y_R; drive (doubles) and fired (ints) of the largest layer.
  const u64 largest = std::max({H.units, V.units, R.units});
  terms.push_back(
      Term{"the layers' scratch vectors",
           add(mul(d, add(add(H.units, V.units), mul(2, R.units))), mul(d + sizeof(int), largest)),
           {&H, &V, &R}});
  // The conditions (ConditionSet): a placement and an affordance code per condition, a test per
  // training condition and per off-grid position, each with its code; a ConditionResult per
  // test in a test point (the learner's and the writer queue's copy).
  u64 offgrid = 0;
  if (c.test_conditions != "training" && c.condition != "none") {
    offgrid = 1;
    for (const auto& k : grid.keys) {
      const auto n = static_cast<u64>(std::max<std::int64_t>(k.second, 0));
      offgrid = mul(offgrid, n >= 2 ? n + 1 : 1);
    }
  }
  const u64 training = c.test_conditions != "offgrid" ? grid.units : 0;
  const u64 tests = add(training, offgrid);
  // Nonzero entries of one affordance code: 1, or for a Gaussian location bump the units within
  // the distance where exp(−D²/(2·obj_encode_var)) underflows to 0 (D² < 1490·var).
  u64 nonzeros = 1;
  if (sees && c.condition == "location" && c.obj_encode_var > 0.0) {
    const double reach = std::sqrt(1490.0 * c.obj_encode_var);
    const u64 across = reach >= 1e9 ? kSaturated : 2 * static_cast<u64>(reach) + 2;
    for (const auto& k : grid.keys)
      nonzeros =
          mul(nonzeros, std::min(static_cast<u64>(std::max<std::int64_t>(k.second, 1)), across));
  }
  const u64 code = add(sizeof(SparseCode), mul(nonzeros, sizeof(int) + sizeof(double)));
  const u64 per_condition = add(sizeof(sim::Condition), code);
  const u64 per_test = add(add(sizeof(TestCondition), code), mul(2, sizeof(ConditionResult)) + 16);
  terms.push_back(Term{"the input conditions and their tests (" + std::to_string(grid.units) +
                           " conditions, " + std::to_string(tests) + " tests, codes of up to " +
                           std::to_string(nonzeros) + " units)",
                       add(mul(grid.units, per_condition), mul(tests, per_test)),
                       {&grid}});
  return terms;
}

std::string format_bytes(u64 bytes) {
  if (bytes == kSaturated) return "more than 16 EiB";
  const char* units[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double value = static_cast<double>(bytes);
  int unit = 0;
  while (value >= 1024.0 && unit < 6) value /= 1024.0, ++unit;
  char text[64];
  std::snprintf(text, sizeof text, unit == 0 ? "%.0f %s" : "%.1f %s", value, units[unit]);
  return text;
}

}  // namespace

std::uint64_t learner_memory_bytes(const Config& config) {
  SizedLayer H, V, R, A, grid;
  u64 total = 0;
  for (const Term& t : memory_terms(config, H, V, R, A, grid)) total = add(total, t.bytes);
  return total;
}

void check_learner_memory(const Config& config) {
  SizedLayer H, V, R, A, grid;
  const std::vector<Term> terms = memory_terms(config, H, V, R, A, grid);
  u64 total = 0;
  for (const Term& t : terms) total = add(total, t.bytes);
  if (total <= kMaxLearnerBytes) return;
  const Term& big = *std::max_element(
      terms.begin(), terms.end(), [](const Term& a, const Term& b) { return a.bytes < b.bytes; });
  // The keys behind the largest term: the code lengths above 1 of its layers, larger layers
  // first; the error's key is the largest of them.
  std::vector<const SizedLayer*> layers = big.layers;
  std::stable_sort(layers.begin(), layers.end(),
                   [](const SizedLayer* a, const SizedLayer* b) { return a->units > b->units; });
  std::string keys;
  const char* key = nullptr;
  std::int64_t key_value = 0;
  for (const SizedLayer* l : layers) {
    for (const auto& [name, value] : l->keys) {
      if (value <= 1) continue;
      bool seen = keys.find(std::string(name) + " = ") != std::string::npos;
      if (seen) continue;
      keys += (keys.empty() ? "" : ", ") + std::string(name) + " = " + std::to_string(value);
      if (value > key_value) key = name, key_value = value;
    }
  }
  std::string message = "a learner would need about " + format_bytes(total) +
                        ", more than the limit of " + format_bytes(kMaxLearnerBytes) +
                        " per learner (docs/SWEEPS.md, \"Limits\"): " + big.what + " alone needs " +
                        format_bytes(big.bytes);
  if (!keys.empty()) message += ", from " + keys + "; make these code lengths smaller";
  throw InputError(SourceLocation{"", 0, key != nullptr ? key : ""}, message);
}

}  // namespace ilgm::learn
