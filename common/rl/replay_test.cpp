#include "rl/replay.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace buckrl::rl {
namespace {

std::vector<float> row(float v, int dim) { return std::vector<float>(dim, v); }

Status put(PrioritizedReplay& r, float tag, std::optional<double> p) {
  const auto o = row(tag, 2), n = row(tag + 0.5f, 2);
  return r.insert({o, 0, tag, 0.9f, n}, p);
}

TEST(SumTree, UpdatesKeepSumsExact) {
  SumTree t(1000);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  for (int k = 0; k < 200000; ++k) ASSERT_TRUE(t.set(rng() % 1000, u(rng)));
  EXPECT_DOUBLE_EQ(t.total(), t.leaf_sum());
  EXPECT_EQ(t.rebuild(), 0.0);
}

TEST(SumTree, FindMatchesALinearScanAndNeverPicksAnEmptyLeaf) {
  for (std::size_t cap : {1u, 7u, 8u, 9u, 100u, 4097u}) {
    SumTree t(cap);
    std::mt19937_64 rng(cap);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<double> p(cap);
    for (std::size_t i = 0; i < cap; ++i) {
      p[i] = (cap > 1 && i % 3 == 1) ? 0.0 : u(rng);  // every third leaf empty
      ASSERT_TRUE(t.set(i, p[i]));
    }
    std::vector<double> masses;
    for (int k = 0; k < 2000; ++k) masses.push_back(u(rng) * t.total());
    masses.push_back(std::nextafter(t.total(), 0.0));  // the upper edge
    masses.push_back(0.0);
    std::vector<std::size_t> got(masses.size()), scratch(masses.size());
    t.find_batch(masses.data(), masses.size(), scratch.data(), got.data());
    for (std::size_t k = 0; k < masses.size(); ++k) {
      ASSERT_LT(got[k], cap);
      EXPECT_GT(p[got[k]], 0.0) << "capacity " << cap << " mass " << masses[k];
      // Linear reference: the leaf whose cumulative range holds the mass (away from edges).
      double acc = 0.0;
      std::size_t ref = 0;
      for (; ref < cap; ++ref) {
        if (masses[k] < acc + p[ref]) break;
        acc += p[ref];
      }
      const double margin = 1e-9 * t.total();
      if (ref < cap && masses[k] > acc + margin && masses[k] < acc + p[ref] - margin)
        EXPECT_EQ(got[k], ref) << "capacity " << cap;
      EXPECT_EQ(t.find(masses[k]), got[k]);
    }
  }
}

TEST(SumTree, RefusesBadPriorities) {
  SumTree t(4);
  EXPECT_TRUE(t.set(0, 1.0));
  EXPECT_FALSE(t.set(1, std::nan("")));
  EXPECT_FALSE(t.set(1, -1.0));
  EXPECT_FALSE(t.set(1, INFINITY));
  EXPECT_FALSE(t.set(9, 1.0));
  EXPECT_EQ(t.total(), 1.0);
}

TEST(PrioritizedReplay, SamplingFrequenciesMatchPriorities) {
  ReplayConfig c;
  c.capacity = 8;
  c.alpha = 1.0;
  PrioritizedReplay r(c, 2, 11);
  const std::vector<double> p{1, 2, 3, 4, 0.5, 0.5, 5, 8};
  double total = 0;
  for (double x : p) total += x + c.priority_eps;
  for (int i = 0; i < 8; ++i) ASSERT_TRUE(put(r, static_cast<float>(i), p[i]).ok());
  std::vector<long> hits(8, 0);
  Batch b;
  const int rounds = 20000, n = 32;
  for (int k = 0; k < rounds; ++k) {
    ASSERT_TRUE(r.sample(n, 0.4, b).ok());
    for (auto i : b.index) ++hits[i];
  }
  const double draws = double(rounds) * n;
  for (int i = 0; i < 8; ++i) {
    const double expected = (p[i] + c.priority_eps) / total;
    const double sd = std::sqrt(expected * (1 - expected) / draws);
    EXPECT_NEAR(hits[i] / draws, expected, 5 * sd + 1e-3) << "slot " << i;
  }
}

TEST(PrioritizedReplay, AlphaFlattensPriorities) {
  ReplayConfig c;
  c.capacity = 2;
  c.alpha = 0.5;
  c.priority_eps = 1e-9;
  PrioritizedReplay r(c, 2, 5);
  ASSERT_TRUE(put(r, 0, 1.0).ok());
  ASSERT_TRUE(put(r, 1, 9.0).ok());  // p^0.5: 1 vs 3 -> 25 % vs 75 %
  Batch b;
  long second = 0, draws = 0;
  for (int k = 0; k < 20000; ++k) {
    ASSERT_TRUE(r.sample(4, 1.0, b).ok());
    for (auto i : b.index) {
      second += i == 1;
      ++draws;
    }
  }
  EXPECT_NEAR(double(second) / draws, 0.75, 0.01);
}

TEST(PrioritizedReplay, ImportanceWeightsMatchHandComputation) {
  ReplayConfig c;
  c.capacity = 4;
  c.alpha = 1.0;
  c.priority_eps = 1e-12;
  PrioritizedReplay r(c, 2, 1);
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(put(r, float(i), double(i + 1)).ok());  // p = 1,2,3,4
  Batch b;
  const double beta = 0.5;
  ASSERT_TRUE(r.sample(64, beta, b).ok());
  // w_i = (N P(i))^-beta / max_batch; P(i) = (i+1)/10, N = 4.
  double wmax = 0;
  for (auto i : b.index) wmax = std::max(wmax, std::pow(4.0 * (i + 1) / 10.0, -beta));
  for (std::size_t k = 0; k < b.size; ++k) {
    const double w = std::pow(4.0 * (b.index[k] + 1) / 10.0, -beta) / wmax;
    EXPECT_NEAR(b.weight[k], w, 1e-6);
    EXPECT_EQ(b.reward[k], float(b.index[k]));  // rows copied with their slot
    EXPECT_EQ(b.next_obs[k * 2], float(b.index[k]) + 0.5f);
  }
}

TEST(PrioritizedReplay, NewItemsEnterAtMaxPriority) {
  ReplayConfig c;
  c.capacity = 4;
  PrioritizedReplay r(c, 2, 1);
  ASSERT_TRUE(put(r, 0, 7.0).ok());
  ASSERT_TRUE(put(r, 1, std::nullopt).ok());
  EXPECT_NEAR(r.leaf_priority(1), r.leaf_priority(0), 1e-12);
  EXPECT_NEAR(r.max_priority(), 7.0 + c.priority_eps, 1e-12);
}

TEST(PrioritizedReplay, RefusesNanAndNegativePrioritiesAndChangesNothing) {
  ReplayConfig c;
  c.capacity = 4;
  PrioritizedReplay r(c, 2, 1);
  ASSERT_TRUE(put(r, 0, 1.0).ok());
  EXPECT_FALSE(put(r, 1, std::nan("")).ok());
  EXPECT_FALSE(put(r, 1, -2.0).ok());
  EXPECT_EQ(r.size(), 1u);
  const std::vector<std::uint64_t> idx{0};
  const std::vector<float> bad{std::nanf("")}, neg{-1.0f};
  EXPECT_FALSE(r.update_priorities(idx, bad).ok());
  EXPECT_FALSE(r.update_priorities(idx, neg).ok());
  const std::vector<std::uint64_t> out_of_range{3};
  const std::vector<float> one{1.0f};
  EXPECT_FALSE(r.update_priorities(out_of_range, one).ok());
  EXPECT_NEAR(r.leaf_priority(0), 1.0 + c.priority_eps, 1e-12);
  const auto o = row(std::nanf(""), 2);
  EXPECT_FALSE(r.insert({o, 0, 0.f, 1.f, o}).ok());
  const auto short_row = row(1.f, 1);
  EXPECT_FALSE(r.insert({short_row, 0, 0.f, 1.f, short_row}).ok());
}

TEST(PrioritizedReplay, FifoEvictionAtCapacityKeepsSumsExact) {
  ReplayConfig c;
  c.capacity = 5;
  c.alpha = 1.0;
  PrioritizedReplay r(c, 2, 1);
  for (int i = 0; i < 12; ++i) ASSERT_TRUE(put(r, float(i), double(i)).ok());
  EXPECT_EQ(r.size(), 5u);
  EXPECT_EQ(r.inserted(), 12u);
  // Slots hold the newest five (7..11) in ring order: slot = i % 5.
  for (int i = 7; i < 12; ++i) {
    EXPECT_EQ(r.row(i % 5).reward, float(i));
    EXPECT_EQ(r.row(i % 5).next_obs[1], float(i) + 0.5f);
  }
  EXPECT_EQ(r.check_and_rebuild(), 0.0);
}

TEST(PrioritizedReplay, UniformModeIgnoresPriorities) {
  ReplayConfig c;
  c.capacity = 2;
  c.prioritized = false;
  PrioritizedReplay r(c, 2, 9);
  ASSERT_TRUE(put(r, 0, 1.0).ok());
  ASSERT_TRUE(put(r, 1, 1000.0).ok());
  Batch b;
  long first = 0, n = 0;
  for (int k = 0; k < 5000; ++k) {
    ASSERT_TRUE(r.sample(8, 0.4, b).ok());
    for (std::size_t j = 0; j < b.size; ++j) {
      first += b.index[j] == 0;
      ++n;
      EXPECT_EQ(b.weight[j], 1.0f);
    }
  }
  EXPECT_NEAR(double(first) / n, 0.5, 0.02);
}

TEST(PrioritizedReplay, BetaAnnealsToOne) {
  ReplayConfig c;
  c.capacity = 2;
  c.beta0 = 0.4;
  c.beta_steps = 100;
  PrioritizedReplay r(c, 2, 1);
  EXPECT_DOUBLE_EQ(r.beta(0), 0.4);
  EXPECT_DOUBLE_EQ(r.beta(50), 0.7);
  EXPECT_DOUBLE_EQ(r.beta(500), 1.0);
}

}  // namespace
}  // namespace buckrl::rl
