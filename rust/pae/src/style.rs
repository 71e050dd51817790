//! Do phase features tell styles apart? (BENCHMARKS `style`, seed Fig. 2.)
//! k-nearest-neighbour classification of per-clip features.

/// Result of [`knn_accuracy`].
#[derive(Clone, Debug, PartialEq)]
pub struct KnnResult {
    /// Fraction of query clips whose predicted label is right.
    pub accuracy: f64,
    /// Accuracy of always answering the most common reference label.
    pub majority_chance: f64,
    /// 1 / number of distinct reference labels.
    pub uniform_chance: f64,
    pub queries: usize,
    pub labels: usize,
}

/// k-NN (Euclidean, features standardised by the reference set's mean and
/// standard deviation; ties broken by the nearest neighbour's label) of each
/// query's label among `reference` (`(label, features)` each).
pub fn knn_accuracy(
    reference: &[(String, Vec<f32>)],
    queries: &[(String, Vec<f32>)],
    k: usize,
) -> KnnResult {
    let d = reference.first().map(|r| r.1.len()).unwrap_or(0);
    let n = reference.len().max(1) as f64;
    let mean: Vec<f64> = (0..d)
        .map(|i| reference.iter().map(|r| r.1[i] as f64).sum::<f64>() / n)
        .collect();
    let std: Vec<f64> = (0..d)
        .map(|i| {
            (reference
                .iter()
                .map(|r| (r.1[i] as f64 - mean[i]).powi(2))
                .sum::<f64>()
                / n)
                .sqrt()
                .max(1e-12)
        })
        .collect();
    let z = |v: &[f32]| -> Vec<f64> {
        v.iter()
            .enumerate()
            .map(|(i, x)| (*x as f64 - mean[i]) / std[i])
            .collect()
    };
    let refs: Vec<(String, Vec<f64>)> = reference.iter().map(|(l, v)| (l.clone(), z(v))).collect();
    let mut labels: Vec<&str> = reference.iter().map(|r| r.0.as_str()).collect();
    labels.sort();
    labels.dedup();
    let mut correct = 0usize;
    for (label, v) in queries {
        let q = z(v);
        let mut dist: Vec<(f64, &str)> = refs
            .iter()
            .map(|(l, r)| {
                (
                    r.iter().zip(&q).map(|(a, b)| (a - b).powi(2)).sum::<f64>(),
                    l.as_str(),
                )
            })
            .collect();
        dist.sort_by(|a, b| a.0.total_cmp(&b.0));
        let top = &dist[..k.min(dist.len())];
        let mut best: Option<(&str, usize)> = None;
        for (_, l) in top {
            let count = top.iter().filter(|(_, m)| m == l).count();
            // First (nearest) label reaching the highest count wins.
            if best.is_none_or(|(_, c)| count > c) {
                best = Some((l, count));
            }
        }
        if best.is_some_and(|(l, _)| l == label) {
            correct += 1;
        }
    }
    let most_common_ref = labels
        .iter()
        .max_by_key(|l| reference.iter().filter(|r| r.0 == **l).count())
        .copied()
        .unwrap_or("");
    let q = queries.len().max(1) as f64;
    KnnResult {
        accuracy: correct as f64 / q,
        majority_chance: queries.iter().filter(|x| x.0 == most_common_ref).count() as f64 / q,
        uniform_chance: 1.0 / labels.len().max(1) as f64,
        queries: queries.len(),
        labels: labels.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separable_clusters_are_found() {
        let p = |l: &str, x: f32, y: f32| (l.to_string(), vec![x, y]);
        let reference = vec![
            p("a", 0.0, 0.0),
            p("a", 0.1, 0.0),
            p("a", 0.0, 0.1),
            p("b", 5.0, 5.0),
            p("b", 5.1, 5.0),
            p("b", 5.0, 5.1),
        ];
        let queries = vec![p("a", 0.05, 0.05), p("b", 4.9, 5.2), p("a", 4.8, 5.0)];
        let r = knn_accuracy(&reference, &queries, 3);
        assert!((r.accuracy - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!((r.labels, r.queries), (2, 3));
        assert!((r.uniform_chance - 0.5).abs() < 1e-12);
    }
}
