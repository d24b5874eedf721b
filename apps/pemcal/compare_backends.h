// The pieces of an optimizer comparison shared by `pemcal compare` (one log,
// compare.cc) and `pemcal experiment` with experiment.kind: compare (many
// logs, experiment_compare.cc): the list of optimizer sections, the blocks
// with a known truth, one backend's run from the layout's start; and two
// small helpers the experiments' tables use too.
#ifndef PEMCAL_APPS_PEMCAL_COMPARE_BACKENDS_H_
#define PEMCAL_APPS_PEMCAL_COMPARE_BACKENDS_H_

#include <iosfwd>
#include <string>
#include <vector>

#include "apps/pemcal/commands.h"

namespace pemcal {

/// The value named `name` among `values`; null when absent.
const NamedValue* FindNamedValue(const std::vector<NamedValue>& values, const std::string& name);

/// A CSV field: quoted (with inner quotes doubled) when it holds a comma, a
/// quote or a line break; the tables of `pemcal compare` and of experiments.
std::string CsvField(const std::string& text);

/// One entry of an optimizer list: its label ("" when not given) and backend.
struct CompareEntry {
  std::string label;
  OptimizerChoice choice;
};

/// section.List(key): each an optimizer section plus an optional `label`;
/// problems (missing or empty list, an entry that is not a map) are
/// recorded in `section`.
std::vector<CompareEntry> ParseCompareEntries(const ConfigNode& section, const std::string& key);

/// The free blocks of `problem` whose true value `truth` holds in the
/// reported units: the RMS-error columns.
std::vector<std::string> TruthBlocks(const CalibrationProblem& problem,
                                     const std::vector<NamedValue>& truth);

/// Runs one backend from the layout's start (MinimizeWithFrozenWeights, so
/// every backend starts from the same weights) with `threads` threads per
/// evaluation, timing the minimisation; the RMS error of each truth block.
CompareRow RunCompareBackend(CalibrationProblem& problem,
                             const CompareEntry& entry,
                             int threads,
                             std::ostream* iteration_log,
                             const std::vector<std::string>& truth_blocks,
                             const std::vector<NamedValue>& truth);

}  // namespace pemcal

#endif  // PEMCAL_APPS_PEMCAL_COMPARE_BACKENDS_H_
