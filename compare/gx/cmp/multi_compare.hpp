// Several experiments against several simulations, as in the seed paper's Figs. 9-10: every
// experiment matched in every simulation at its F6 (CompareRun per pair), and per experiment a
// ranking of the simulations by each distance, with the simulations indistinguishable from the
// best one by W1(S6) (docs/compare.md, "Several experiments, several simulations").
//
// Ranking: for each distance the simulations are ordered by the bias-corrected estimate at their
// matched state. Indistinguishable from the best: the paired bootstrap of best_fit.hpp over the
// experiment's particles, applied to the simulations' matched frames (one experiment resample
// shared by every simulation). Pairs without a match (F6_exp not crossed in the chosen stage)
// are listed with their reason and ranked only with allow_outside (at their closest frame).
#pragma once
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "gx/cmp/compare_run.hpp"

namespace gx::cmp {

struct PairResult {
  std::size_t exp = 0, sim = 0;  // indices into the inputs
  bool compared = false;         // result holds a comparison (matched, or closest frame with allow_outside)
  bool matched = false;          // F6_exp crossed in the stage window
  std::string no_match_reason;   // when !matched
  CompareResult result;
};

struct ExperimentRanking {
  std::size_t exp = 0;
  std::vector<std::size_t> pairs;  // indices into MultiCompare::pairs() of this experiment's compared pairs
  // Per distance name (w1_s6, ks_s6, js_q6w4, energy_q6w4): `pairs` entries ordered by estimate.
  std::map<std::string, std::vector<std::size_t>> order;
  BestFitResult best;  // over `pairs` (its indices are positions in `pairs`)
};

// "mu 0.2, A 0.13d, 17 periods": friction, amplitude in particle diameters (from the run's
// parameters) and the matched state's periods; the file name when the parameters are missing.
std::string protocol_label(const SideInfo& sim, double periods);

// Compute object: MultiCompare mc(options); mc.compute(exps, sims); mc.pairs(); mc.rankings().
class MultiCompare {
 public:
  explicit MultiCompare(CompareOptions options) : options_(std::move(options)) {}
  // exps and sims must outlive the call. Throws what CompareRun throws except NoMatchError
  // (recorded per pair); `progress` (may be null) gets one line per pair.
  void compute(const std::vector<const SideLoader*>& exps, const std::vector<const SideLoader*>& sims,
               std::ostream* progress = nullptr);
  const std::vector<PairResult>& pairs() const { return pairs_; }
  const std::vector<ExperimentRanking>& rankings() const { return rankings_; }
  bool all_matched() const;

 private:
  void rank(const std::vector<const SideLoader*>& exps, const std::vector<const SideLoader*>& sims);
  CompareOptions options_;
  std::vector<PairResult> pairs_;
  std::vector<ExperimentRanking> rankings_;
};

// The distances compare ranks by, in order, and the matched state's interval of each.
const std::vector<std::string>& ranked_distances();
const Interval& distance_interval(const MatchedState& m, const std::string& name);
const PermutationTest& distance_test(const MatchedState& m, const std::string& name);

}  // namespace gx::cmp
