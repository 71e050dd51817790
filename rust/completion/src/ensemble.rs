//! Ensembles: networks trained apart complete the same window and their
//! answers are averaged. Unlike the fine-tunes of one network, whose answers
//! are alike, networks from different starts err differently, so their mean
//! is nearer the truth than their average error.

use phasemp_motion::blend::blend_global;
use phasemp_motion::Motion;

use crate::error::{CompletionError, Result};
use crate::infer::Completer;
use crate::observed::Observed;

/// The running mean of `answers` (one skeleton and length): each joint's
/// global rotation SLERPed, the root LERPed, by [`blend_global`] — the `k`-th
/// answer weighs `1/k` against the mean of those before it.
pub fn mean(answers: &[Motion]) -> Result<Motion> {
    let Some((first, rest)) = answers.split_first() else {
        return Err(CompletionError::Observation(
            "an ensemble's mean of no answers".into(),
        ));
    };
    let mut out = first.clone();
    for (i, next) in rest.iter().enumerate() {
        out = blend_global(&out, next, 1.0 / (i + 2) as f32)?;
    }
    Ok(out)
}

/// `obs` completed by every network of `members` (each by `complete`, e.g.
/// mirror-averaged) and averaged by [`mean`]; frames observed as whole exact
/// poses come back bit for bit.
pub fn complete_averaged(
    members: &[&Completer],
    obs: &Observed,
    complete: impl Fn(&Completer, &Observed) -> Result<Motion>,
) -> Result<Motion> {
    let answers = members
        .iter()
        .map(|m| complete(m, obs))
        .collect::<Result<Vec<_>>>()?;
    let mut out = mean(&answers)?;
    obs.restore_exact(&mut out);
    Ok(out)
}
