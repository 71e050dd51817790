//! Benchmark protocols (BENCHMARKS.md). (Being written.)
