//! Principal component analysis for the 2D embeddings of the figures.

use nalgebra::{DMatrix, SymmetricEigen};

/// A linear map to the top principal components.
#[derive(Clone, Debug)]
pub struct Pca {
    pub mean: Vec<f64>,
    /// `[components][features]`, unit rows, by decreasing variance.
    pub components: Vec<Vec<f64>>,
    /// Variance along each component.
    pub variance: Vec<f64>,
}

impl Pca {
    /// Fits `components` principal axes to `rows` (`[samples][features]`).
    /// Each axis's sign is fixed so that its largest entry is positive.
    ///
    /// # Panics
    /// On no rows, rows of different lengths, or more components than features.
    pub fn fit(rows: &[Vec<f32>], components: usize) -> Pca {
        assert!(!rows.is_empty(), "PCA of no rows");
        let d = rows[0].len();
        assert!(
            rows.iter().all(|r| r.len() == d),
            "PCA rows of different lengths"
        );
        assert!(
            components <= d,
            "PCA: {components} components of {d} features"
        );
        let n = rows.len() as f64;
        let mut mean = vec![0.0f64; d];
        for r in rows {
            for (m, v) in mean.iter_mut().zip(r) {
                *m += *v as f64 / n;
            }
        }
        let mut cov = DMatrix::<f64>::zeros(d, d);
        for r in rows {
            let c: Vec<f64> = r.iter().zip(&mean).map(|(v, m)| *v as f64 - m).collect();
            for i in 0..d {
                for j in i..d {
                    cov[(i, j)] += c[i] * c[j] / n;
                }
            }
        }
        for i in 0..d {
            for j in 0..i {
                cov[(i, j)] = cov[(j, i)];
            }
        }
        let eig = SymmetricEigen::new(cov);
        let mut order: Vec<usize> = (0..d).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let mut comps = Vec::with_capacity(components);
        let mut variance = Vec::with_capacity(components);
        for &k in order.iter().take(components) {
            let mut v: Vec<f64> = eig.eigenvectors.column(k).iter().copied().collect();
            let big = v
                .iter()
                .copied()
                .fold(0.0f64, |a, x| if x.abs() > a.abs() { x } else { a });
            if big < 0.0 {
                v.iter_mut().for_each(|x| *x = -*x);
            }
            comps.push(v);
            variance.push(eig.eigenvalues[k].max(0.0));
        }
        Pca {
            mean,
            components: comps,
            variance,
        }
    }

    /// Coordinates of one row along the components.
    pub fn project(&self, row: &[f32]) -> Vec<f64> {
        self.components
            .iter()
            .map(|c| {
                c.iter()
                    .zip(row)
                    .zip(&self.mean)
                    .map(|((a, v), m)| a * (*v as f64 - m))
                    .sum()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_long_axis() {
        // Points along (1, 1) with a little spread along (1, −1).
        let rows: Vec<Vec<f32>> = (0..50)
            .map(|i| {
                let t = i as f32 / 10.0 - 2.5;
                let e = if i % 2 == 0 { 0.05 } else { -0.05 };
                vec![t + e, t - e]
            })
            .collect();
        let p = Pca::fit(&rows, 2);
        let c = &p.components[0];
        assert!((c[0] - c[1]).abs() < 1e-2 && c[0] > 0.0, "{c:?}");
        assert!(p.variance[0] > 100.0 * p.variance[1]);
        let x = p.project(&[1.0, 1.0]);
        assert!(
            (x[0] - 2f64.sqrt() * (1.0 - p.mean[0])).abs() < 1e-2,
            "{x:?}"
        );
    }
}
