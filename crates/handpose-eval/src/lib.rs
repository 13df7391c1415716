//! Benchmark metrics for hand pose estimation (ICVL, NYU, MSRA) and their plots.
#![warn(missing_docs)]
