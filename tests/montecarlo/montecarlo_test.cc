// The Monte Carlo sampler and statistics, checked by statistics: uniformity, stratification,
// known quantiles inside their intervals at the stated coverage, Wilson coverage, copula
// rank correlation, exact order-independent sums, truncation to the schema's rules.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <set>

#include "analysis/montecarlo.h"
#include "common/error.h"
#include "config/loader.h"

namespace recoil::analysis::mc {
namespace {

Design one_input(const std::string& dist, Sampler s = Sampler::Random, std::uint64_t seed = 1, std::uint64_t n = 1000) {
  return make_design({parse_input(dist)}, {}, s, seed, n);
}

// The standard normal quantile by bisection on erfc: independent of the code under test.
double normal_quantile(double p) {
  double lo = -10, hi = 10;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

Row row_of(std::uint64_t index, std::vector<double> inputs, std::optional<double> metric0) {
  Row r;
  r.index = index;
  r.inputs = std::move(inputs);
  r.ok = true;
  r.metrics.assign(metric_names().size(), std::nullopt);
  r.metrics[0] = metric0;
  return r;
}

TEST(Philox, MatchesTheKnownAnswerOfItsAuthorsForAZeroCounterAndKey) {
  const auto r = philox4x32({0, 0, 0, 0}, {0, 0});
  EXPECT_EQ(r[0], 0x6627e8d5u);
  EXPECT_EQ(r[1], 0xe169c58du);
  EXPECT_EQ(r[2], 0xbc57ac4cu);
  EXPECT_EQ(r[3], 0x9b00dbd8u);
}

TEST(MonteCarloRandom, UniformNumbersPassAChiSquareTestOnAHundredBins) {
  std::vector<double> count(100, 0.0);
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double u = uniform(7, static_cast<std::uint64_t>(i), 3);
    ASSERT_GT(u, 0.0);
    ASSERT_LT(u, 1.0);
    count[static_cast<size_t>(u * 100)] += 1;
  }
  double chi2 = 0;
  for (double c : count) chi2 += (c - n / 100.0) * (c - n / 100.0) / (n / 100.0);
  EXPECT_LT(chi2, 150.0);  // 99 degrees of freedom: P(chi2 > 150) ~ 7e-4
  EXPECT_GT(chi2, 60.0);   // P(chi2 < 60) ~ 6e-4: not suspiciously even
}

TEST(MonteCarloRandom, ASamplesValuesDependOnlyOnTheSeedAndItsIndex) {
  const Design d =
      make_design({parse_input("spring.k=normal(1000 N/m, 40 N/m)"), parse_input("breech.P_max=uniform(8 kN, 9 kN)")},
                  {}, Sampler::Random, 42, 100);
  const auto a = sample_values(d, 57);
  for (std::uint64_t i = 0; i < 57; ++i) sample_values(d, i);  // no hidden state
  EXPECT_EQ(sample_values(d, 57), a);
  const Design other = make_design(d.inputs, {}, Sampler::Random, 43, 100);
  EXPECT_NE(sample_values(other, 57), a);
  EXPECT_NE(sample_values(d, 58), a);
}

TEST(MonteCarloSampler, LatinHypercubePutsExactlyOneSampleInEveryStratumOfEveryInput) {
  const std::uint64_t n = 997;
  const Design d = make_design({parse_input("spring.k=uniform(0, 1)"), parse_input("hand.k_hx=uniform(0, 1)"),
                                parse_input("hand.k_hy=uniform(0, 1)")},
                               {}, Sampler::Lhs, 5, n);
  for (size_t j = 0; j < 3; ++j) {
    std::set<std::uint64_t> strata;
    for (std::uint64_t i = 0; i < n; ++i) strata.insert(static_cast<std::uint64_t>(unit_point(d, i)[j] * n));
    EXPECT_EQ(strata.size(), n) << "input " << j;
  }
  // the inputs' strata are paired differently (not the same permutation)
  int same = 0;
  for (std::uint64_t i = 0; i < n; ++i)
    same += static_cast<int>(unit_point(d, i)[0] * n) == static_cast<int>(unit_point(d, i)[1] * n);
  EXPECT_LT(same, 10);
}

// x^s + a_1 x^(s-1) + ... + a_(s-1) x + 1 is primitive over GF(2) iff x has order 2^s - 1.
bool primitive(int s, std::uint32_t a) {
  const std::uint32_t poly = (1u << s) | (a << 1) | 1u;
  std::uint32_t x = 1;
  const std::uint32_t period = (1u << s) - 1;
  for (std::uint32_t k = 1; k <= period; ++k) {
    x <<= 1;
    if (x & (1u << s)) x ^= poly;
    if (x == 1) return k == period;
  }
  return false;
}

TEST(MonteCarloSampler, SobolUsesPrimitivePolynomialsAndValidDirectionNumbers) {
  for (std::size_t dim = 1; dim < kSobolMaxDims; ++dim) {
    const auto [s, a] = sobol_polynomial(dim);
    EXPECT_TRUE(primitive(s, a)) << "dimension " << dim;
    const auto v = sobol_directions(dim);
    for (int j = 0; j < 32; ++j) {
      const std::uint32_t m = v[j] >> (31 - j);  // m_j: odd and < 2^(j+1)
      EXPECT_EQ(m & 1u, 1u) << dim << " " << j;
      EXPECT_EQ(v[j] & ((1u << (31 - j)) - 1), 0u) << dim << " " << j;
    }
  }
}

TEST(MonteCarloSampler, SobolFillsEveryElementaryIntervalOfTheFirstTwoDimensionsOnce) {
  std::vector<Input> in;
  for (const char* k : {"spring.k", "hand.k_hx"}) in.push_back(parse_input(std::string(k) + "=uniform(0, 1)"));
  const Design d = make_design(in, {}, Sampler::Sobol, 11, 1024);
  const int m = 10;
  std::vector<std::vector<double>> pts;
  for (std::uint64_t i = 0; i < (1u << m); ++i) pts.push_back(unit_point(d, i));
  for (int k = 0; k <= m; ++k) {  // boxes of 2^-k by 2^-(m-k): a (0, m, 2)-net has one point in each
    std::set<std::pair<int, int>> boxes;
    for (const auto& p : pts)
      boxes.insert({static_cast<int>(p[0] * (1 << k)), static_cast<int>(p[1] * (1 << (m - k)))});
    EXPECT_EQ(boxes.size(), 1u << m) << "k = " << k;
  }
}

TEST(MonteCarloSampler, SobolStratifiesEachOfItsTwentyOneDimensions) {
  std::vector<Input> in;
  const char* keys[] = {"pistol.m_r",   "pistol.m_s",     "pistol.J_r",  "pistol.J_s", "pistol.a",   "pistol.b",
                        "pistol.c",     "spring.k",       "spring.F_0",  "slide.k_c1", "slide.b_c1", "slide.b_c2",
                        "hand.k_hx",    "hand.k_hy",      "hand.k_hphi", "hand.b_hx",  "hand.b_hy",  "hand.b_hphi",
                        "breech.P_max", "breech.kappa_Q", "breech.t_e"};
  for (const char* k : keys) in.push_back(parse_input(std::string(k) + "=uniform(0.1, 0.2)"));
  const Design d = make_design(in, {}, Sampler::Sobol, 3, 4096);
  std::vector<std::set<int>> bins(in.size());
  for (std::uint64_t i = 0; i < 4096; ++i) {
    const auto u = unit_point(d, i);
    for (size_t j = 0; j < in.size(); ++j) bins[j].insert(static_cast<int>(u[j] * 4096));
  }
  for (size_t j = 0; j < in.size(); ++j) EXPECT_EQ(bins[j].size(), 4096u) << keys[j];
  in.push_back(parse_input("breech.t_m=uniform(0.1 ms, 0.2 ms)"));
  EXPECT_THROW(make_design(in, {}, Sampler::Sobol, 3, 10), InputError);
}

TEST(MonteCarloDistributions, QuantilesInvertTheirCdfs) {
  for (const char* text : {"spring.k=normal(1000, 40)", "spring.k=lognormal(1000, 1.2)", "spring.k=uniform(500, 900)",
                           "spring.k=triangular(500, 600, 900)"}) {
    const Input in = parse_input(text);
    for (double u : {0.001, 0.05, 0.3, 0.5, 0.77, 0.95, 0.999})
      EXPECT_NEAR(in.dist.cdf(in.dist.quantile(u)), u, 1e-12) << text << " u = " << u;
  }
}

TEST(MonteCarloDistributions, ValuesWithUnitsAreConvertedToSi) {
  const Input in = parse_input("breech.t_m = normal(0.11 ms, 5 us)");
  EXPECT_DOUBLE_EQ(in.dist.p[0], 0.11e-3);
  EXPECT_DOUBLE_EQ(in.dist.p[1], 5e-6);
  EXPECT_EQ(parse_input("spring.k=normal(1 kN/m, 40 N/m)").dist.p[0], 1000.0);
}

TEST(MonteCarloDistributions, TruncationKeepsEveryValueInsideTheKeysRuleWithTheRightShape) {
  // kappa_Q must be in [0, 1): normal(0.5, 1) keeps 38 % of its mass there, symmetric about 0.5.
  const Design d = one_input("breech.kappa_Q=normal(0.5, 1)", Sampler::Random, 9, 20000);
  EXPECT_NEAR(d.inputs[0].u_hi - d.inputs[0].u_lo, 0.3829, 1e-3);
  int below = 0;
  for (std::uint64_t i = 0; i < 20000; ++i) {
    const double x = sample_values(d, i)[0];
    ASSERT_GE(x, 0.0);
    ASSERT_LT(x, 1.0);
    below += x < 0.5;
  }
  EXPECT_NEAR(below / 20000.0, 0.5, 0.015);  // 4.2 sd of a binomial
}

TEST(MonteCarloDistributions, BadDistributionsAreInputErrorsNamingTheProblem) {
  auto message = [](const std::string& t) {
    try {
      parse_input(t);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("spring.kk=normal(1, 2)").find("did you mean 'spring.k'"), std::string::npos);
  EXPECT_NE(message("spring.k=normal(1000 mm, 40)").find("mean"), std::string::npos);  // mm is not N/m
  EXPECT_NE(message("spring.k=normal(1000, -4)").find("sd must be > 0"), std::string::npos);
  EXPECT_NE(message("spring.k=gauss(1000, 4)").find("unknown distribution"), std::string::npos);
  EXPECT_NE(message("spring.k=normal(1000)").find("takes 2 values"), std::string::npos);
  EXPECT_NE(message("series.shots=normal(3, 1)").find("cannot be distributed"), std::string::npos);
  // a real-valued setting: refused by the roles' rule, which the message names
  EXPECT_NE(message("limits.run.max_samples=uniform(1e6, 2e6)")
                .find("limits.run.max_samples is a setting, not a property of the pistol: only physical, calibrated "
                      "and candidate keys can be distributed"),
            std::string::npos)
      << message("limits.run.max_samples=uniform(1e6, 2e6)");
  EXPECT_NE(message("solver.rtol=uniform(1e-9, 1e-8)").find("is a setting"), std::string::npos);
  EXPECT_NE(message("spring.k=uniform(-5, -1)").find("no probability left"), std::string::npos);
  EXPECT_THROW(parse_correlation("a,b=1.5"), InputError);
  EXPECT_THROW(make_design({parse_input("spring.k=normal(1000, 4)")}, {parse_correlation("spring.k,hand.k_hx=0.3")},
                           Sampler::Random, 1, 10),
               InputError);
}

TEST(MonteCarloCopula, CorrelatedInputsGetTheRankCorrelationOfTheirGaussianCopula) {
  const Design d = make_design(
      {parse_input("breech.P_max=normal(8.6 kN, 0.3 kN)"), parse_input("breech.t_m=lognormal(0.11 ms, 1.1)")},
      {parse_correlation("breech.P_max,breech.t_m=0.6")}, Sampler::Random, 4, 20000);
  const size_t n = 20000;
  std::vector<double> a(n), b(n);
  for (size_t i = 0; i < n; ++i) {
    const auto v = sample_values(d, i);
    a[i] = v[0];
    b[i] = v[1];
  }
  auto ranks = [](const std::vector<double>& x) {
    std::vector<size_t> idx(x.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](size_t p, size_t q) { return x[p] < x[q]; });
    std::vector<double> r(x.size());
    for (size_t k = 0; k < idx.size(); ++k) r[idx[k]] = static_cast<double>(k);
    return r;
  };
  const auto ra = ranks(a), rb = ranks(b);
  double m = (n - 1) / 2.0, sab = 0, saa = 0;
  for (size_t i = 0; i < n; ++i) sab += (ra[i] - m) * (rb[i] - m), saa += (ra[i] - m) * (ra[i] - m);
  const double spearman = sab / saa;
  EXPECT_NEAR(spearman, 6 / M_PI * std::asin(0.3), 0.015);  // sd of the estimate ~ 0.005
  // marginals are unchanged by the copula
  std::sort(a.begin(), a.end());
  EXPECT_NEAR(a[n / 2], 8600.0, 15.0);
}

TEST(MonteCarloCopula, ContradictoryCorrelationsAreRejected) {
  std::vector<Input> in{parse_input("spring.k=normal(1000, 4)"), parse_input("hand.k_hx=normal(1000, 4)"),
                        parse_input("hand.k_hy=normal(1000, 4)")};
  EXPECT_THROW(make_design(in,
                           {parse_correlation("spring.k,hand.k_hx=0.9"), parse_correlation("hand.k_hx,hand.k_hy=0.9"),
                            parse_correlation("spring.k,hand.k_hy=-0.9")},
                           Sampler::Random, 1, 10),
               InputError);
}

TEST(MonteCarloStatistics, ExactSumsDoNotDependOnTheOrderOfAddition) {
  std::vector<double> x;
  std::mt19937_64 g(1);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 20000; ++i) x.push_back(u(g) * std::pow(10.0, (i % 40) - 20));
  ExactSum a, b;
  for (double v : x) a.add(v);
  std::shuffle(x.begin(), x.end(), g);
  for (double v : x) b.add(v);
  EXPECT_EQ(a.value(), b.value());
  ExactSum c;
  c.add(1e16);
  c.add(1.0);
  c.add(-1e16);
  c.add(-0.25);
  EXPECT_EQ(c.value(), 0.75);  // naive summation gives -0.25
  ExactSum half1, half2;
  for (size_t i = 0; i < x.size(); ++i) (i < 7000 ? half1 : half2).add(x[i]);
  half2.merge(half1);
  EXPECT_EQ(half2.value(), a.value());
}

TEST(MonteCarloStatistics, PercentileIntervalsCoverTheTrueQuantileAtLeastNinetyFivePercentOfTheTime) {
  const int reps = 300;
  const std::uint64_t n = 400;
  int cover50 = 0, cover95 = 0;
  for (int rep = 0; rep < reps; ++rep) {
    const Design d = one_input("spring.k=normal(1000, 40)", Sampler::Random, 1000 + rep, n);
    Accumulator acc(d, {});
    for (std::uint64_t i = 0; i < n; ++i) acc.add(row_of(i, sample_values(d, i), 1.0));
    const Summary s = acc.finish();
    const auto& p = s.inputs[0].percentiles;
    ASSERT_EQ(p.size(), 5u);
    const double q50 = 1000, q95 = 1000 + 40 * normal_quantile(0.95);
    ASSERT_TRUE(p[2].lo && p[2].hi && p[3].lo && p[3].hi);
    cover50 += *p[2].lo <= q50 && q50 <= *p[2].hi;
    cover95 += *p[3].lo <= q95 && q95 <= *p[3].hi;
  }
  // The order-statistic interval has coverage >= 95 % by construction (a little more: discrete).
  // 300 repetitions: sd of the observed coverage ~ 1.3 %.
  EXPECT_GE(cover50 / double(reps), 0.92);
  EXPECT_GE(cover95 / double(reps), 0.92);
  EXPECT_LE(cover50 / double(reps), 0.995);
  EXPECT_LE(cover95 / double(reps), 0.995);
}

TEST(MonteCarloStatistics, PercentilesOfALargeNormalSampleMatchItsQuantiles) {
  const std::uint64_t n = 100000;
  const Design d = one_input("spring.k=normal(1000, 40)", Sampler::Lhs, 2, n);
  Accumulator acc(d, {});
  for (std::uint64_t i = 0; i < n; ++i) acc.add(row_of(i, sample_values(d, i), 1.0));
  const Summary s = acc.finish();
  const auto& c = s.inputs[0];
  EXPECT_NEAR(c.mean, 1000.0, 0.05);  // LHS: far tighter than 40 / sqrt(n) = 0.13
  EXPECT_NEAR(c.sd, 40.0, 0.05);
  for (const auto& p : c.percentiles) {
    const double truth = 1000 + 40 * normal_quantile(p.p);
    EXPECT_NEAR(p.value, truth, 0.3) << p.p;
    ASSERT_TRUE(p.lo && p.hi);
    EXPECT_LE(*p.lo, p.value);
    EXPECT_GE(*p.hi, p.value);
  }
  EXPECT_LT(s.input_hist[0].bins(), 30000u);  // bounded by the range (2^14 per octave), not by n
}

TEST(MonteCarloStatistics, WilsonIntervalsCoverARareProbabilityNinetyFivePercentOfTheTime) {
  const double p = 0.03;
  const int n = 400, reps = 2000;
  int covered = 0;
  for (int rep = 0; rep < reps; ++rep) {
    int k = 0;
    for (int i = 0; i < n; ++i) k += uniform(77, static_cast<std::uint64_t>(rep) * n + i, 0) < p;
    const auto [lo, hi] = wilson(static_cast<std::uint64_t>(k), n);
    covered += lo <= p && p <= hi;
  }
  // Wilson's actual coverage at n p = 12 oscillates around 95 % (93-96 %); sd of the estimate 0.5 %.
  EXPECT_GT(covered / double(reps), 0.925);
  EXPECT_LT(covered / double(reps), 0.975);
  const auto [lo0, hi0] = wilson(0, 100);
  EXPECT_EQ(lo0, 0.0);
  EXPECT_NEAR(hi0, 0.037, 0.001);  // ~ 3.84 / (100 + 3.84): the rule of three's cousin
}

TEST(MonteCarloStatistics, RankCorrelationIsOneForAMonotoneMetricAndNearZeroForAnUnrelatedOne) {
  const std::uint64_t n = 5000;
  const Design d = make_design({parse_input("spring.k=normal(1000, 40)"), parse_input("hand.k_hx=uniform(1, 2)")}, {},
                               Sampler::Random, 8, n);
  Accumulator acc(d, {});
  std::vector<Row> rows;
  for (std::uint64_t i = 0; i < n; ++i) {
    auto v = sample_values(d, i);
    rows.push_back(row_of(i, v, std::exp(v[0] / 500.0)));  // monotone in spring.k, independent of k_hx
  }
  for (const auto& r : rows) acc.add(r);
  for (const auto& r : rows) acc.add_rank(r);
  const Summary s = acc.finish();
  ASSERT_TRUE(s.rank[0][0] && s.rank[1][0]);
  EXPECT_NEAR(*s.rank[0][0], 1.0, 1e-6);
  EXPECT_LT(std::abs(*s.rank[1][0]), 4.0 / std::sqrt(double(n)));
  EXPECT_FALSE(s.rank[0][1]);  // metric 1 is never defined here
}

TEST(MonteCarloStatistics, DoNotDependOnTheOrderOfTheRows) {
  const std::uint64_t n = 3000;
  const Design d = one_input("spring.k=triangular(500, 900, 1000)", Sampler::Sobol, 5, n);
  std::vector<Row> rows;
  for (std::uint64_t i = 0; i < n; ++i) {
    auto v = sample_values(d, i);
    rows.push_back(row_of(i, v, v[0] * 1e-3 + (i % 7 == 0 ? 0.5 : 0.0)));
  }
  Accumulator a(d, {{"phi_max", 1.2}}), b(d, {{"phi_max", 1.2}});
  for (const auto& r : rows) a.add(r);
  for (const auto& r : rows) a.add_rank(r);
  std::mt19937 g(3);
  std::shuffle(rows.begin(), rows.end(), g);
  for (const auto& r : rows) b.add(r);
  for (const auto& r : rows) b.add_rank(r);
  const Summary sa = a.finish(), sb = b.finish();
  EXPECT_EQ(sa.metrics[0].mean, sb.metrics[0].mean);
  EXPECT_EQ(sa.metrics[0].sd, sb.metrics[0].sd);
  for (size_t k = 0; k < 5; ++k) EXPECT_EQ(sa.metrics[0].percentiles[k].value, sb.metrics[0].percentiles[k].value);
  EXPECT_EQ(*sa.rank[0][0], *sb.rank[0][0]);
  EXPECT_EQ(sa.limits[0].failures, sb.limits[0].failures);
  EXPECT_EQ(sa.scatters[0].x, sb.scatters[0].x);
}

TEST(MonteCarloRun, ARealSampleOfTheP64RunsAndAnImpossibleOneFailsWithItsReason) {
  const config::Config base = config::load_default();
  const Design d = make_design({parse_input("spring.k=normal(1000 N/m, 40 N/m)")}, {}, Sampler::Random, 1, 10);
  config::Config scratch = base;
  const Row r = run_sample(d, 3, scratch, {});
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(scratch.params.k, r.inputs[0]);
  EXPECT_GT(*r.metrics[0], 0.05);  // phi_max of the P-64: several degrees
  // e_1 >= s_max breaks a rule over two keys: a failed sample, not an exception
  const Design bad = make_design({parse_input("slide.e_1=uniform(40 mm, 50 mm)")}, {}, Sampler::Random, 1, 10);
  const Row f = run_sample(bad, 0, scratch, {});
  EXPECT_FALSE(f.ok);
  EXPECT_NE(f.reason.find("slide.e_1"), std::string::npos) << f.reason;
}

// Samples run side by side (2 threads, windows of 4) give the rows of one thread, in index order:
// each depends only on (seed, index). The ThreadSanitizer stage runs it (label tsan).
TEST(MonteCarloRun, TwoThreadsGiveTheRowsOfOneInIndexOrder) {
  const config::Config base = config::load_default();
  const Design d =
      make_design({parse_input("spring.k=normal(1000 N/m, 40 N/m)"), parse_input("breech.P_max=uniform(8 kN, 9 kN)")},
                  {}, Sampler::Random, 7, 10);
  std::vector<std::vector<Row>> by_threads(2);
  for (int threads : {1, 2})
    run_samples(
        d, base, {}, 0, d.samples, threads,
        [&](std::vector<Row>& rows) {
          for (auto& r : rows) by_threads[static_cast<size_t>(threads - 1)].push_back(std::move(r));
        },
        4);
  ASSERT_EQ(by_threads[0].size(), d.samples);
  ASSERT_EQ(by_threads[1].size(), d.samples);
  for (std::uint64_t i = 0; i < d.samples; ++i) {
    const Row &a = by_threads[0][i], &b = by_threads[1][i];
    EXPECT_EQ(a.index, i);
    EXPECT_EQ(b.index, i);
    EXPECT_EQ(a.inputs, b.inputs) << i;
    ASSERT_TRUE(a.ok && b.ok) << a.reason << b.reason;
    EXPECT_EQ(a.metrics, b.metrics) << i;
  }
}

}  // namespace
}  // namespace recoil::analysis::mc
