//! Retargeting onto the canonical skeleton by bone map. (Being written.)
