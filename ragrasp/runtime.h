#pragma once
// Process-level settings that must be right before any work starts.

namespace ragrasp {

// libgomp reads OMP_WAIT_POLICY once, when it loads: with the default (active spinning) the two cores of a
// small machine fight each other and a forward pass runs 3x slower (shared/design/NOTES.md). When the
// variable is unset this sets it to PASSIVE and re-executes the program; it returns only when the policy is
// in place (or the user chose one).
void ensure_openmp_policy(int argc, char** argv);

}  // namespace ragrasp
