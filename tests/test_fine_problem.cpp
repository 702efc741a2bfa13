// FineProblem (src/fine_problem.hpp): the sightings' derived state follows
// the keys it was computed at. A setter that skips a pass because its key
// is unchanged must leave exactly what the pass would have computed, and
// one whose key did change must not keep stale numbers: a random sequence
// of setters on one problem is held against a fresh problem that computes
// each part once, at the keys the sequence left it at.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "../src/fine_problem.hpp"
#include "tcal/rotation.hpp"
#include "tcal/simulate.hpp"
#include "test_support.hpp"

using namespace tcal;
using namespace tcal::fine_detail;

namespace {

/// Sightings whose directions can move (INS rates, targets at a range).
std::vector<Sighting> movable_sightings(std::mt19937_64& rng, int n) {
  Calibration truth;
  truth.T_i_t = euler_to_matrix(test::random_euler(rng, 2.0));
  std::vector<Sighting> s;
  for (int k = 0; k < n; ++k) {
    const TruePose pose{test::random_attitude(rng),
                        {test::uniform(rng, 0, 360), test::uniform(rng, 0, 60)}};
    s.push_back(simulate_sighting(truth, pose, NoiseModel{}, rng, std::to_string(k + 1)));
    s.back().ins_rate_deg_s = Eigen::Vector3d(test::uniform(rng, -5, 5), test::uniform(rng, -2, 2),
                                              test::uniform(rng, -2, 2));
    s.back().range_m = test::uniform(rng, 200, 3000);
  }
  return s;
}

struct State {
  const Params* directions = nullptr;  // nullptr: as prepared
  const Params* cov_at = nullptr;
  const Params* cov_directions = nullptr;
  const Params* w_cov_at = nullptr;
  const Params* w_cov_directions = nullptr;
  const NoiseScale* w_scale = nullptr;
};

}  // namespace

TEST(FineProblem, ItsStateIsWhatItsKeysSay) {
  std::mt19937_64 rng(test::kSeed + 301);
  const auto s = movable_sightings(rng, 40);
  NoiseModel nm;
  nm.position_m = 2.0;
  const Movable moves{true, true};
  // Parameters that differ from P[0] in one scalar each: a quaternion
  // component (kept unit: x with w), a term of each role, the latency, one
  // lever component (a key that read only some of them would keep stale
  // numbers for the others).
  std::vector<Params> P(11);
  P[1].q = {0.02, 0, 0, std::sqrt(1 - 0.02 * 0.02)};
  P[2].q = {0, 0.02, 0, std::sqrt(1 - 0.02 * 0.02)};
  P[3].q = {0, 0, 0.02, std::sqrt(1 - 0.02 * 0.02)};
  P[4].terms[static_cast<int>(MountTerm::NPAE)] = deg_to_rad(0.3);
  P[5].terms[static_cast<int>(MountTerm::IE)] = deg_to_rad(0.3);
  P[6].terms[static_cast<int>(MountTerm::HASA)] = deg_to_rad(0.3);
  P[7].latency_s = 0.2;
  P[8].lever_i_m = {1.5, 0, 0};
  P[9].lever_i_m = {0, -1.5, 0};
  P[10].lever_i_m = {0, 0, 1.5};
  std::vector<NoiseScale> S(3);
  S[1].theta = {0.5, 3.0};
  S[2] = S[1];
  S[2].position = 7.0;

  for (int trial = 0; trial < 60; ++trial) {
    FineProblem prob(prepare(s, nm, 0.0, Vec3::Zero(), moves), nm);
    State st;
    prob.whiten(P[0], S[0]);
    st.cov_at = st.w_cov_at = &P[0];
    st.w_scale = &S[0];
    std::uniform_int_distribution<int> op(0, 3), pick(0, static_cast<int>(P.size()) - 1),
        scale(0, 2);
    for (int step = 0; step < 12; ++step) {
      const Params& p = P[pick(rng)];
      const NoiseScale& sc = S[scale(rng)];
      switch (op(rng)) {
        case 0:
          prob.set_directions(p);
          st.directions = &p;
          break;
        case 1:
          prob.whiten(p, sc);
          st.cov_at = st.w_cov_at = &p;
          st.cov_directions = st.w_cov_directions = st.directions;
          st.w_scale = &sc;
          break;
        case 2:
          prob.set_covariances(p);
          st.cov_at = &p;
          st.cov_directions = st.directions;
          break;
        default:
          prob.rescale(sc);
          st.w_cov_at = st.cov_at;
          st.w_cov_directions = st.cov_directions;
          st.w_scale = &sc;
      }
    }
    // The reference: each part computed once, from a fresh preparation.
    FineProblem ref(prepare(s, nm, 0.0, Vec3::Zero(), moves), nm);
    if (st.w_cov_directions) ref.set_directions(*st.w_cov_directions);
    ref.whiten(*st.w_cov_at, *st.w_scale);
    FineProblem ref_q(prepare(s, nm, 0.0, Vec3::Zero(), moves), nm);
    if (st.cov_directions) ref_q.set_directions(*st.cov_directions);
    ref_q.set_covariances(*st.cov_at);
    FineProblem ref_u(prepare(s, nm, 0.0, Vec3::Zero(), moves), nm);
    if (st.directions) ref_u.set_directions(*st.directions);
    for (std::size_t k = 0; k < s.size(); ++k) {
      const Obs& o = prob.sightings()[k];
      EXPECT_EQ(o.W(), ref.sightings()[k].W()) << "trial " << trial << " sighting " << k;
      for (int g = 0; g < kNoiseGroups; ++g)
        EXPECT_EQ(o.Q(g), ref_q.sightings()[k].Q(g)) << "trial " << trial << " group " << g;
      EXPECT_EQ(o.Qp(), ref_q.sightings()[k].Qp()) << "trial " << trial;
      EXPECT_EQ(o.u_i, ref_u.sightings()[k].u_i) << "trial " << trial;
    }
  }
}

// What each part of the key stands for changes the numbers: a key that
// left one out would keep them stale, which the test above would see only
// if the part mattered.
TEST(FineProblem, EveryPartOfTheKeyMovesTheWhitening) {
  std::mt19937_64 rng(test::kSeed + 302);
  const auto s = movable_sightings(rng, 10);
  NoiseModel nm;
  nm.position_m = 2.0;
  FineProblem base(prepare(s, nm, 0.0, Vec3::Zero(), {true, true}), nm);
  base.whiten(Params{}, NoiseScale{});
  const Eigen::Matrix2d W0 = base.sightings()[3].W();
  Params rot, terms, late, lever;
  rot.set_R(euler_to_matrix(EulerRad{0.05, 0.02, 0.3}));
  terms.terms[static_cast<int>(MountTerm::NPAE)] = deg_to_rad(5.0);
  late.latency_s = 0.5;
  lever.lever_i_m = {20.0, 0.0, 5.0};
  NoiseScale scaled;
  scaled.theta = {0.5, 3.0};
  NoiseScale positions = scaled;
  positions.position = 9.0;
  const auto W_at = [&](const Params& p, const NoiseScale& sc, bool directions) {
    FineProblem x(prepare(s, nm, 0.0, Vec3::Zero(), {true, true}), nm);
    if (directions) x.set_directions(p);
    x.whiten(directions ? Params{} : p, sc);
    return Eigen::Matrix2d(x.sightings()[3].W());
  };
  const auto differ = [](const Eigen::Matrix2d& a, const Eigen::Matrix2d& b) {
    return (a - b).norm() > 1e-9 * b.norm();
  };
  EXPECT_TRUE(differ(W_at(rot, NoiseScale{}, false), W0));
  EXPECT_TRUE(differ(W_at(terms, NoiseScale{}, false), W0));
  EXPECT_TRUE(differ(W_at(late, NoiseScale{}, true), W0));
  EXPECT_TRUE(differ(W_at(lever, NoiseScale{}, true), W0));
  EXPECT_TRUE(differ(W_at(Params{}, scaled, false), W0));
  EXPECT_TRUE(differ(W_at(Params{}, positions, false), W_at(Params{}, scaled, false)));
}
