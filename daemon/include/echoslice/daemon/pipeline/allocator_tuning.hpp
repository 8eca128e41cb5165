#pragma once
// Every arriving scan allocates a pixel buffer of 0.1–10 MB and frees one a little later.
// glibc serves such sizes with a fresh mmap each time (and trims the heap it frees into), so
// every scan's pages fault in anew: 12 % of `bench ingest` went to page faults
// (docs/performance.md). Call once at the start of main, before any thread starts.

namespace echoslice::daemon {

// Keeps large blocks on the heap for reuse: allocations up to 64 MiB come from the heap
// instead of mmap, and up to 512 MiB of freed heap stays mapped.
void keep_scan_buffers_mapped();

}  // namespace echoslice::daemon
