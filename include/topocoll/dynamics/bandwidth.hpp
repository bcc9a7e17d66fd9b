#pragma once
// A STREAM-like triad (a = b + s c) to measure the memory bandwidth of this machine
// in the same run as a benchmark: the roofline of a memory-bound kernel.
#include <cstddef>

namespace topocoll {

/// Best-of-`repeats` triad bandwidth in bytes per second over arrays of `doubles`
/// elements (3 x 8 bytes moved per element), with `threads` threads.
double triad_bandwidth(std::size_t doubles, int threads, int repeats = 5);

}  // namespace topocoll
