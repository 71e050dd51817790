//! Frame-rate resampling. (Being written.)
