#pragma once
// Process-level settings that must be right before any work starts.

namespace ragrasp {

// libgomp reads OMP_WAIT_POLICY once, when it loads. ragrasp runs one torch thread per core and little else,
// so its threads should spin between parallel regions rather than sleep: a 128 px training step is hundreds
// of small operators, and waking sleeping threads for each cost 20-25 % of training speed on the 2-core
// machine (PASSIVE 12-15 images/s, ACTIVE 16-19). (Python's torch is another matter: there PASSIVE was the
// fix, shared/design/NOTES.md.) When the variable is unset this sets it to ACTIVE and re-executes the program;
// it returns only when the policy is in place (or the user chose one, e.g. PASSIVE to share the cores).
void ensure_openmp_policy(int argc, char** argv);

// glibc's malloc hands large freed blocks back to the kernel (munmap, heap trimming), so every forward pass
// faults its activations and attention maps in again: a 416 px RAGT-3/3 pass took ~47,000 page faults
// (~180 MB). On these virtual machines that cost up to 3-4x the pass's time while other jobs ran (little on
// an idle machine). This keeps freed memory in the process (no mmap for large blocks, no trimming); the
// peak stays reserved. RAGRASP_DEFAULT_MALLOC=1 leaves glibc's defaults (for comparisons). Returns whether
// it applied.
bool keep_freed_memory();

}  // namespace ragrasp
