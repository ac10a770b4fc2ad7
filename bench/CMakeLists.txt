# bench/: benchmarks (Google Benchmark or table-printing binaries); see docs/benchmarks.md.
