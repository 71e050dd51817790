//! Mean and standard deviation of feature vectors (Welford's algorithm, f64).

use serde::{Deserialize, Serialize};

/// Running per-feature mean and standard deviation.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FeatureStats {
    pub count: u64,
    pub mean: Vec<f64>,
    m2: Vec<f64>,
}

impl FeatureStats {
    pub fn new(features: usize) -> FeatureStats {
        FeatureStats {
            count: 0,
            mean: vec![0.0; features],
            m2: vec![0.0; features],
        }
    }

    /// Adds one sample (`[features]`).
    pub fn push(&mut self, x: &[f32]) {
        assert_eq!(x.len(), self.mean.len(), "feature count mismatch");
        self.count += 1;
        let n = self.count as f64;
        for ((m, s), &v) in self.mean.iter_mut().zip(self.m2.iter_mut()).zip(x) {
            let d = v as f64 - *m;
            *m += d / n;
            *s += d * (v as f64 - *m);
        }
    }

    /// Merges another accumulator (Chan et al.), for parallel passes.
    pub fn merge(&mut self, other: &FeatureStats) {
        if other.count == 0 {
            return;
        }
        if self.count == 0 {
            *self = other.clone();
            return;
        }
        let (na, nb) = (self.count as f64, other.count as f64);
        let n = na + nb;
        for i in 0..self.mean.len() {
            let d = other.mean[i] - self.mean[i];
            self.mean[i] += d * nb / n;
            self.m2[i] += other.m2[i] + d * d * na * nb / n;
        }
        self.count += other.count;
    }

    /// Population standard deviation per feature, floored at `min_std`.
    pub fn std(&self, min_std: f64) -> Vec<f64> {
        let n = self.count.max(1) as f64;
        self.m2
            .iter()
            .map(|s| (s / n).sqrt().max(min_std))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_std_and_merge() {
        let mut a = FeatureStats::new(1);
        let mut b = FeatureStats::new(1);
        for v in [1.0, 2.0, 3.0] {
            a.push(&[v]);
        }
        for v in [4.0, 5.0] {
            b.push(&[v]);
        }
        a.merge(&b);
        assert_eq!(a.count, 5);
        assert!((a.mean[0] - 3.0).abs() < 1e-12);
        assert!((a.std(0.0)[0] - 2f64.sqrt()).abs() < 1e-12);
    }
}
