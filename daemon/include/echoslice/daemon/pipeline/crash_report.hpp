#pragma once
// A daemon that dies of a fault should say so in its log: which signal, and where. Call once
// at the start of main, before any thread starts.

namespace echoslice::daemon {

// On SIGSEGV, SIGBUS, SIGFPE, SIGILL or SIGABRT: the signal's name and a backtrace (frames
// as module+offset, for addr2line) on stderr, then the default action, so that the exit
// status and a core dump are as without it. SIGPIPE is ignored: a write to a peer that has
// gone is an EPIPE error for its caller, never the end of the process.
void report_fatal_signals();

}  // namespace echoslice::daemon
