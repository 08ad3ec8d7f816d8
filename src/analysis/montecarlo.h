// Monte Carlo over shooters, ammunition and tolerances (recoil montecarlo, docs/montecarlo.md).
//
// A Design is a list of Inputs (a configuration key and its distribution, truncated to the
// key's schema bounds), optional correlations between inputs (a Gaussian copula), a sampler
// (random, lhs, sobol), a seed and a number of samples. The unit point of sample i depends
// only on (seed, i, samples): it is made from a counter-based generator (Philox4x32-10 keyed by
// the seed, counter = sample index and input), never from a generator state carried from one
// sample to the next. So any split of the indices (threads, MPI ranks, shards) gives the same
// samples, bit for bit.
//
// Statistics are order-independent and held in bounded memory:
//  - sums and sums of squares in an exact (fixed-point, carry-save) accumulator, so the mean
//    and sd do not depend on the order in which rows arrive;
//  - percentiles and ranks from a log-binned histogram with 2^14 bins per octave (relative bin
//    width 6.1e-5), each bin keeping its count, smallest and largest value; the memory is
//    bounded by the range of the values, not by N;
//  - rank correlations (Spearman) from mid-ranks of the histogram bins (values in one bin are
//    ties), summed in 128-bit integers; this needs a second pass over the rows.
// Percentile confidence intervals are distribution-free order-statistic intervals (binomial);
// probabilities of a limit failing carry a Wilson score interval.
//
// Pure: no files. Throws InputError for a malformed distribution, correlation or design.
#pragma once
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "analysis/sweep.h"
#include "common/units.h"
#include "config/config.h"

namespace recoil::analysis::mc {

__extension__ typedef __int128 Int128;  // exact rank sums (GCC/Clang)
__extension__ typedef unsigned __int128 UInt128;

// ---- counter-based random numbers ----

/// Philox4x32-10 (Salmon et al., SC 2011): a bijection of the 128-bit counter under a 64-bit key.
std::array<std::uint32_t, 4> philox4x32(std::array<std::uint32_t, 4> counter, std::array<std::uint32_t, 2> key);

/// A uniform number in the open interval (0, 1) with 53 random bits, from (seed, index, stream).
double uniform(std::uint64_t seed, std::uint64_t index, std::uint32_t stream);

// ---- distributions ----

enum class DistKind { Normal, Lognormal, Uniform, Triangular };

/// A distribution; parameters SI (lognormal: median SI, gsd dimensionless).
struct Distribution {
  DistKind kind = DistKind::Normal;
  std::vector<double> p;  ///< normal: mean, sd; lognormal: median, gsd; uniform: lo, hi; triangular: lo, mode, hi
  double cdf(double x) const;
  double quantile(double u) const;  ///< u in (0, 1)
  const char* name() const;         ///< "normal", ...
  std::vector<std::string> param_names() const;
  double mean() const;
  double sd() const;
};

/// One varied key.
struct Input {
  std::string key;  ///< "spring.k"
  units::Dim dim = units::Dim::None;
  std::string text;  ///< the distribution as given, e.g. "normal(1000 N/m, 40 N/m)"
  Distribution dist;
  double lo = 0, hi = 0;  ///< truncation bounds (the schema's rule; may be infinite)
  bool lo_open = false, hi_open = false;
  double u_lo = 0, u_hi = 1;  ///< cdf at the bounds: the kept probability is u_hi - u_lo
  /// The value for a unit number u in (0, 1): the truncated distribution's quantile.
  double value(double u) const;
};

/// Parses "spring.k=normal(1000 N/m, 40 N/m)": the key must be a real-valued key of a model
/// section (pistol, spring, slide, hand, breech, effects.*); values take units of the key's
/// dimension (gsd is dimensionless). Throws InputError naming the text and the rule.
Input parse_input(const std::string& text);

/// A correlation of two inputs: the correlation of their normal scores (Gaussian copula).
struct Correlation {
  std::string a, b;
  double rho = 0;
};

/// Parses "breech.P_max,breech.t_m=0.6". Throws InputError.
Correlation parse_correlation(const std::string& text);

enum class Sampler { Random, Lhs, Sobol };
const char* to_string(Sampler s);
/// "random", "lhs", "sobol"; throws InputError otherwise.
Sampler parse_sampler(const std::string& text);

/// The largest number of inputs the Sobol sampler takes (its table of direction numbers).
inline constexpr std::size_t kSobolMaxDims = 21;

struct Design {
  std::vector<Input> inputs;
  std::vector<Correlation> correlations;
  Sampler sampler = Sampler::Random;
  std::uint64_t seed = 1;
  std::uint64_t samples = 1000;
  std::vector<double> cholesky;  ///< lower factor of the normal-score correlation matrix, row-major; empty if none
  std::vector<std::uint32_t> sobol_shift;              ///< per input, the random digital shift of the Sobol sampler
  std::vector<std::array<std::uint32_t, 32>> sobol_v;  ///< per input, its direction numbers (sobol only)
};

/// Checks and completes a design (keys distinct, correlations between given inputs, a
/// positive definite correlation matrix, sobol dimensions). Throws InputError.
Design make_design(std::vector<Input> inputs, std::vector<Correlation> correlations, Sampler sampler,
                   std::uint64_t seed, std::uint64_t samples);

/// The unit point of sample `index` (before the copula): one u in (0, 1) per input.
std::vector<double> unit_point(const Design& d, std::uint64_t index);

/// The input values (SI) of sample `index`: sampler, copula, truncated quantiles.
std::vector<double> sample_values(const Design& d, std::uint64_t index);

/// Sobol direction numbers of dimension `dim` (0-based), 32 bits: V[j] for bit j of the index.
std::array<std::uint32_t, 32> sobol_directions(std::size_t dim);
/// The primitive polynomial of Sobol dimension `dim` >= 1: degree s and coefficients a (Joe and Kuo).
std::pair<int, std::uint32_t> sobol_polynomial(std::size_t dim);

// ---- one sample ----

struct Row {
  std::uint64_t index = 0;
  std::vector<double> inputs;  ///< SI, in design order
  bool ok = false;
  std::string reason;                          ///< why it failed ("" when ok)
  std::vector<std::optional<double>> metrics;  ///< in metric_names() order; empty if failed
};

/// The metrics of a sample, in order: results::metric_table() then "drift".
const std::vector<std::string>& metric_names();
/// The metrics a design review reads first (report answer, plots, the scatter's candidates).
const std::vector<std::string>& main_metrics();
units::Dim metric_dim(const std::string& name);

/// Runs sample `index` on `scratch` (a copy of the base configuration; the design's keys are
/// overwritten). A simulation failure or a sample that breaks a rule over several keys is a
/// failed row with its reason.
Row run_sample(const Design& d, std::uint64_t index, config::Config& scratch, const ModelBuilder& build);

/// Runs samples [first, last) on `threads` threads in windows of `window` and hands each
/// window's rows, in index order, to `sink`. Memory is one window.
void run_samples(const Design& d, const config::Config& base, const ModelBuilder& build, std::uint64_t first,
                 std::uint64_t last, int threads, const std::function<void(std::vector<Row>&)>& sink,
                 std::size_t window = 2048);

// ---- statistics ----

/// Exact sum of doubles (fixed point over the whole double range, carry-save limbs): the
/// result does not depend on the order of addition.
class ExactSum {
 public:
  void add(double x);
  void merge(const ExactSum& o);
  double value() const;  ///< rounded (deterministic for a given exact value)

 private:
  void normalize();
  static constexpr int kLimbs = 70;  // 32 bits each from 2^-1074
  std::array<std::int64_t, kLimbs> limb_{};
  int pending_ = 0;
};

/// Log-binned histogram: bins of 2^-14 relative width keyed by the value's bits. The occupied
/// bins are a sorted array (40 bytes a bin with the rank index) with a small unsorted buffer of
/// new keys merged in batches, so that memory is bounded by the range of the values (at most
/// 2^14 bins per octave), not by their number.
class LogHistogram {
 public:
  struct Bin {
    std::uint64_t count = 0;
    double min = 0, max = 0;
  };
  void add(double x);
  void merge(const LogHistogram& o);
  std::uint64_t count() const { return n_; }
  std::size_t bins() const;
  /// The k-th smallest value (1-based), interpolated inside its bin between the bin's min and max.
  double order_statistic(std::uint64_t k) const;
  /// 2 x mid-rank of x among the values (ties = same bin): 2 (count below) + count + 1.
  std::uint64_t twice_midrank(double x) const;
  /// Fraction of values <= x (whole bins).
  double ecdf(double x) const;
  /// (value, cumulative fraction) at every bin's max, in order (the empirical CDF).
  std::vector<std::pair<double, double>> cdf_points() const;
  /// Counts in `n` equal bins over [lo, hi] (values of a log bin go to where its midpoint falls).
  std::vector<double> counts(double lo, double hi, int n) const;

 private:
  struct Entry {
    std::int64_t key;
    Bin bin;
  };
  void add_entry(const Entry& e);
  void flush() const;                   // merges the buffer into the sorted bins
  void freeze() const;                  // flush, then the rank index
  mutable std::vector<Entry> sorted_;   // by key, one entry per occupied bin
  mutable std::vector<Entry> pending_;  // new keys, unsorted, possibly repeated
  std::uint64_t n_ = 0;
  mutable std::vector<std::uint64_t> below_;  // count of values in bins before each sorted entry
  mutable bool frozen_ = false;
};

/// A binomial proportion's Wilson score interval at z (1.96: 95 %).
std::pair<double, double> wilson(std::uint64_t k, std::uint64_t n, double z = 1.959963984540054);

/// Ranks (1-based) of the order statistics bounding the p-quantile with >= `level` coverage
/// (distribution-free, from Binomial(n, p)); nullopt on a side that needs more samples.
std::pair<std::optional<std::uint64_t>, std::optional<std::uint64_t>> quantile_ci_ranks(std::uint64_t n, double p,
                                                                                        double level = 0.95);

/// The percentiles reported, as fractions.
const std::vector<double>& percentile_levels();  // 0.01 0.05 0.5 0.95 0.99

struct Percentile {
  double p = 0;
  double value = 0;
  std::optional<double> lo, hi;  ///< 95 % order-statistic interval
};

struct ColumnStats {
  std::string name;
  units::Dim dim = units::Dim::None;
  std::uint64_t n = 0;          ///< defined values
  std::uint64_t undefined = 0;  ///< ok rows without a value (e.g. no backstop contact)
  double mean = 0, sd = 0, min = 0, max = 0;
  double mean_lo = 0, mean_hi = 0;  ///< 95 % interval of the mean (normal approximation)
  std::vector<Percentile> percentiles;
};

struct LimitStats {
  std::string metric;
  double limit = 0;
  std::uint64_t failures = 0, n = 0;  ///< exceedances among the ok rows with a value
  double p = 0, lo = 0, hi = 0;       ///< estimate and Wilson 95 % interval
};

struct Scatter {
  std::string input, metric;
  double rho = 0;
  std::vector<double> x, y;  ///< the first samples by index (at most kScatterPoints)
};

struct Summary {
  std::uint64_t rows = 0, ok = 0, failed = 0;
  std::map<std::string, std::uint64_t> failure_reasons;  ///< first line of each reason -> count (at most 20)
  std::vector<ColumnStats> inputs, metrics;
  std::vector<LimitStats> limits;
  LimitStats any_limit;                                  ///< a run failed or any limit failed
  LimitStats failed_run;                                 ///< simulation failures
  std::vector<std::vector<std::optional<double>>> rank;  ///< [input][metric] Spearman; nullopt if undefined
  std::vector<Scatter> scatters;                         ///< strongest |rho| pairs, at most 4
  std::vector<LogHistogram> input_hist, metric_hist;     ///< for the report's plots
};

inline constexpr std::size_t kScatterPoints = 2000;

/// Statistics over rows given in any order, in two passes: every row to add(), then every row
/// again to add_rank(), then finish().
class Accumulator {
 public:
  Accumulator(const Design& d, std::vector<config::Limit> limits);
  void add(const Row& r);
  void add_rank(const Row& r);
  Summary finish() const;

 private:
  struct Column {
    std::uint64_t n = 0, undefined = 0;
    ExactSum s1, s2;
    LogHistogram h;
  };
  struct RankSums {
    std::uint64_t n = 0;
    Int128 sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  };
  const Design& d_;
  std::vector<config::Limit> limits_;
  std::vector<Column> in_, out_;
  std::vector<RankSums> ranks_;  // [input * metrics + metric]
  std::uint64_t rows_ = 0, ok_ = 0, failed_ = 0, any_ = 0;
  std::vector<std::uint64_t> limit_fail_, limit_n_;
  std::map<std::string, std::uint64_t> reasons_;
  std::vector<std::pair<std::uint64_t, std::vector<double>>> first_;  // (index, inputs + metrics) of the first rows
};

}  // namespace recoil::analysis::mc
