#pragma once
// The bad-data report shared by the readers and prepare: every problem found, named by file, and what
// the caller chose to do about it (skip the sample, or refuse the whole set).
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "ragrasp/core/choices.h"

namespace ragrasp {

enum class BadDataPolicy {
  skip,    // leave bad samples out; they are counted and listed in the report
  refuse,  // throw std::runtime_error listing every problem
};

constexpr std::array<Choice<BadDataPolicy>, 2> choice_names(BadDataPolicy) {
  return {{{BadDataPolicy::skip, "skip"}, {BadDataPolicy::refuse, "refuse"}}};
}

struct DataIssue {
  std::string file;     // the file at fault (or the folder, for a missing subset)
  std::string problem;  // what is wrong with it
};

struct DataReport {
  std::vector<DataIssue> issues;  // sorted by file path
  std::size_t kept = 0;           // samples that passed every check
  std::size_t skipped = 0;        // samples and lone files left out because of an issue

  bool clean() const { return issues.empty(); }
  // One line of counts, then one "file: problem" line per issue.
  std::string format() const;
};

// Under refuse, throws std::runtime_error whose message is `what` followed by report.format();
// under skip, or when the report is clean, returns.
void enforce_policy(const DataReport& report, BadDataPolicy policy, const std::string& what);

}  // namespace ragrasp
