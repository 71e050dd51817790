//! Foot contact labels. (Being written.)
