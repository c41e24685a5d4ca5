#include "datasets/data_issues.h"

#include <stdexcept>

#include <fmt/format.h>

namespace ragrasp {

std::string DataReport::format() const {
  std::string out = fmt::format("{} samples kept, {} skipped, {} problems\n", kept, skipped, issues.size());
  for (const DataIssue& issue : issues) out += fmt::format("  {}: {}\n", issue.file, issue.problem);
  return out;
}

void enforce_policy(const DataReport& report, BadDataPolicy policy, const std::string& what) {
  if (policy == BadDataPolicy::skip || report.clean()) return;
  throw std::runtime_error(fmt::format("{}: refusing bad data (policy 'refuse')\n{}", what, report.format()));
}

}  // namespace ragrasp
