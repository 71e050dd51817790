//! The unidirectional phase update ("Eq. 10", DESIGN.md) and the stage-2
//! smoothing built on it.
//!
//! Eq. 10: `s_(t+1) = s_t + f_t·Δt (mod 1)` with `f_t ≥ 0`: the phase vector of
//! every channel turns one way, at a rate set by its frequency.

use crate::track::PhaseTrack;

/// Passes of [`smooth_phase`] in stage 2 (seed D.2: "repeated five times").
pub const SMOOTH_PASSES: usize = 5;
/// Default weight of a frame's own (extracted) phase in [`smooth_phase`].
pub const SMOOTH_BLEND: f32 = 0.5;

/// Wraps a phase difference (cycles) into `[−0.5, 0.5)`.
pub fn wrap_half(d: f32) -> f32 {
    d - (d + 0.5).floor()
}

/// Eq. 10: the phase one step of `dt` seconds later, in `[0, 1)` (negative
/// frequencies count as 0, so the phase never moves backwards).
pub fn advance_phase(shift: f32, frequency: f32, dt: f32) -> f32 {
    (shift + frequency.max(0.0) * dt).rem_euclid(1.0)
}

/// Stage-2 smoothing: for `passes` passes, every frame `t ≥ 1` (in order, so
/// each frame sees the already-smoothed previous frame) becomes the blend of
/// its own parameters (weight `blend`) and those of frame `t − 1` advanced by
/// Eq. 10 (weight `1 − blend`):
/// * phase: `s_t ← ŝ + blend · wrap(s_t − ŝ)` with `ŝ = s_(t−1) + f_(t−1)·Δt`,
///   taken the short way round the circle; the step from `s_(t−1)` is then kept
///   in `[0, 0.5)` cycles, so the smoothed phase only moves forward;
/// * frequency, amplitude, offset (which Eq. 10 carries over unchanged):
///   `x_t ← x_(t−1) + blend · (x_t − x_(t−1))`, with `f ≥ 0`.
///
/// Frame 0 only gets `f ≥ 0` and `s` wrapped into `[0, 1)`. `blend = 1` leaves
/// the phase as extracted; `blend = 0` propagates frame 0 by Eq. 10 alone.
/// `blend` is clamped to `[0, 1]`; `Δt = 1 / track.fps`.
pub fn smooth_phase(track: &mut PhaseTrack, passes: usize, blend: f32) {
    let w = if blend.is_nan() {
        1.0
    } else {
        blend.clamp(0.0, 1.0)
    };
    let c = track.channels;
    let frames = track.frames();
    let dt = 1.0 / track.fps;
    for i in 0..c.min(track.shift.len()) {
        track.frequency[i] = track.frequency[i].max(0.0);
        track.shift[i] = track.shift[i].rem_euclid(1.0);
    }
    for _ in 0..passes {
        for t in 1..frames {
            for ch in 0..c {
                let (p, i) = ((t - 1) * c + ch, t * c + ch);
                let (s0, f0) = (track.shift[p], track.frequency[p]);
                let predicted = s0 + f0 * dt;
                let blended = predicted + w * wrap_half(track.shift[i] - predicted);
                let step = wrap_half(blended - s0).clamp(0.0, 0.5);
                track.shift[i] = (s0 + step).rem_euclid(1.0);
                let f = f0 + w * (track.frequency[i] - f0);
                track.frequency[i] = f.max(0.0);
                track.amplitude[i] =
                    track.amplitude[p] + w * (track.amplitude[i] - track.amplitude[p]);
                track.offset[i] = track.offset[p] + w * (track.offset[i] - track.offset[p]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noisy_track(frames: usize, f: f32, fps: f32) -> PhaseTrack {
        let mut t = PhaseTrack::zeros(frames, 1, fps);
        for i in 0..frames {
            // Deterministic "noise" up to ±0.15 cycles.
            let noise = 0.15 * ((i as f32 * 2.399).sin());
            t.shift[i] = (i as f32 * f / fps + noise).rem_euclid(1.0);
            t.frequency[i] = f + 0.3 * (i as f32 * 1.7).cos();
            t.amplitude[i] = 1.0;
        }
        t
    }

    #[test]
    fn wrap_and_advance() {
        assert!((wrap_half(0.7) + 0.3).abs() < 1e-6);
        assert!((wrap_half(-0.7) - 0.3).abs() < 1e-6);
        assert!((advance_phase(0.9, 1.0, 0.2) - 0.1).abs() < 1e-6);
        assert_eq!(advance_phase(0.4, -3.0, 1.0), 0.4);
    }

    #[test]
    fn smoothing_only_moves_forward_and_reduces_noise() {
        let (fps, f) = (30.0, 1.2);
        let raw = noisy_track(300, f, fps);
        let mut s = raw.clone();
        smooth_phase(&mut s, SMOOTH_PASSES, SMOOTH_BLEND);
        let steps = |t: &PhaseTrack| -> Vec<f32> {
            (1..t.frames())
                .map(|i| wrap_half(t.shift[i] - t.shift[i - 1]))
                .collect()
        };
        assert!(
            steps(&s).iter().all(|d| *d >= 0.0),
            "smoothed phase moved backwards"
        );
        assert!(
            steps(&raw).iter().any(|d| *d < 0.0),
            "the test track should have backward steps"
        );
        // The step size settles near f·Δt.
        let var = |v: &[f32]| {
            let m = v.iter().sum::<f32>() / v.len() as f32;
            v.iter().map(|x| (x - m) * (x - m)).sum::<f32>() / v.len() as f32
        };
        assert!(var(&steps(&s)) < 0.25 * var(&steps(&raw)));
        assert!(s.frequency.iter().all(|f| *f >= 0.0));
        assert!(s.shift.iter().all(|x| (0.0..1.0).contains(x)));
    }

    #[test]
    fn blend_one_keeps_a_clean_forward_phase() {
        let mut t = PhaseTrack::zeros(50, 2, 30.0);
        for i in 0..50 {
            for c in 0..2 {
                t.shift[i * 2 + c] = (i as f32 * 0.03 + c as f32 * 0.25).rem_euclid(1.0);
                t.frequency[i * 2 + c] = 0.9;
            }
        }
        let before = t.clone();
        smooth_phase(&mut t, 5, 1.0);
        for (a, b) in t.shift.iter().zip(&before.shift) {
            assert!(wrap_half(a - b).abs() < 1e-5);
        }
        // blend = 0: pure propagation from frame 0.
        let mut p = before.clone();
        smooth_phase(&mut p, 1, 0.0);
        for i in 0..50 {
            let expect = (before.shift[0] + i as f32 * 0.9 / 30.0).rem_euclid(1.0);
            assert!(wrap_half(p.shift[i * 2] - expect).abs() < 1e-4);
        }
    }
}
