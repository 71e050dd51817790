//! Motion data sets. (Being written.)
