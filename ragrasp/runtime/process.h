#pragma once
// Process-level settings that must be right before any work starts.

namespace ragrasp {

// libgomp reads OMP_WAIT_POLICY once, when it loads. ragrasp runs one torch thread per core and little else,
// so its threads should spin between parallel regions rather than sleep: a small training step is hundreds
// of small operators, and waking sleeping threads for each slows training down most where cores are few
// (docs/speed.md). A service is the exception: it idles between requests and runs torch from its batching
// thread, and the spinning workers of the thread that built the model would hold a core while it waits.
// When the variable is unset this sets it to `policy` (ACTIVE or PASSIVE) and re-executes the program; it
// returns when a policy is in place (or the user chose one), or when re-executing failed, and then the program
// carries on with libgomp's default policy.
void ensure_openmp_policy(char** argv, const char* policy);

// glibc's malloc hands large freed blocks back to the kernel (munmap, heap trimming), so every forward pass
// faults its activations and attention maps in again, page faults that cost most on a loaded virtual machine
// (docs/speed.md). This keeps freed memory in the process (no mmap for large blocks, no trimming); the peak
// stays reserved. RAGRASP_DEFAULT_MALLOC=1 leaves glibc's defaults (for comparisons). Returns whether it
// applied.
bool keep_freed_memory();

// A write past the file-size limit (ulimit -f) would kill the process with SIGXFSZ and leave a half-written
// temporary file; ignored, the write fails with EFBIG ("File too large") and the writer reports it as it
// reports a full disk.
void report_write_limits();

}  // namespace ragrasp
