//! A phase track: the periodic parameters of every frame of a motion.

use serde::{Deserialize, Serialize};

/// One channel's periodic parameters at one frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChannelPhase {
    /// Phase shift, cycles, in `[0, 1)`.
    pub shift: f32,
    /// Frequency, Hz, ≥ 0.
    pub frequency: f32,
    /// Amplitude, ≥ 0 (latent units).
    pub amplitude: f32,
    /// Offset (latent units).
    pub offset: f32,
}

impl ChannelPhase {
    /// The 2D phase vector `(A·sin 2πs, A·cos 2πs)`.
    pub fn vector(&self) -> [f32; 2] {
        let a = std::f32::consts::TAU * self.shift;
        [self.amplitude * a.sin(), self.amplitude * a.cos()]
    }
}

/// Per frame and latent channel `(s, f, A, b)`.
///
/// # Shapes
/// `shift`, `frequency`, `amplitude`, `offset`: `[frames * channels]`, frame-major.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseTrack {
    /// Frames per second of the track (that of the motion it came from).
    pub fps: f32,
    pub channels: usize,
    pub shift: Vec<f32>,
    pub frequency: Vec<f32>,
    pub amplitude: Vec<f32>,
    pub offset: Vec<f32>,
}

impl PhaseTrack {
    /// A track of `frames` frames, all zero.
    pub fn zeros(frames: usize, channels: usize, fps: f32) -> PhaseTrack {
        let n = frames * channels;
        PhaseTrack {
            fps,
            channels,
            shift: vec![0.0; n],
            frequency: vec![0.0; n],
            amplitude: vec![0.0; n],
            offset: vec![0.0; n],
        }
    }

    pub fn frames(&self) -> usize {
        self.shift.len().checked_div(self.channels).unwrap_or(0)
    }

    pub fn get(&self, frame: usize, channel: usize) -> ChannelPhase {
        let i = frame * self.channels + channel;
        ChannelPhase {
            shift: self.shift[i],
            frequency: self.frequency[i],
            amplitude: self.amplitude[i],
            offset: self.offset[i],
        }
    }

    pub fn set(&mut self, frame: usize, channel: usize, p: ChannelPhase) {
        let i = frame * self.channels + channel;
        self.shift[i] = p.shift;
        self.frequency[i] = p.frequency;
        self.amplitude[i] = p.amplitude;
        self.offset[i] = p.offset;
    }

    /// The phase vectors of one frame, `[2 * channels]`:
    /// `(A·sin 2πs, A·cos 2πs)` per channel.
    pub fn phase_vector(&self, frame: usize) -> Vec<f32> {
        (0..self.channels)
            .flat_map(|c| self.get(frame, c).vector())
            .collect()
    }

    /// What the prior reads per frame (DESIGN.md), `[3 * channels]`:
    /// `(A·sin 2πs, A·cos 2πs)` per channel, then `f` per channel.
    pub fn network_features(&self, frame: usize) -> Vec<f32> {
        let mut v = self.phase_vector(frame);
        v.extend((0..self.channels).map(|c| self.get(frame, c).frequency));
        v
    }

    /// Per-clip summary for style analysis (seed Fig. 2, BENCHMARKS `style`),
    /// `[2 * channels]`: the mean amplitude per channel, then the mean frequency.
    pub fn mean_amplitude_frequency(&self) -> Vec<f32> {
        let n = self.frames().max(1) as f32;
        let mut out = vec![0.0f32; 2 * self.channels];
        for t in 0..self.frames() {
            for c in 0..self.channels {
                let p = self.get(t, c);
                out[c] += p.amplitude / n;
                out[self.channels + c] += p.frequency / n;
            }
        }
        out
    }

    /// The frames `start..end` as a new track.
    pub fn slice(&self, start: usize, end: usize) -> PhaseTrack {
        let r = start * self.channels..end * self.channels;
        PhaseTrack {
            fps: self.fps,
            channels: self.channels,
            shift: self.shift[r.clone()].to_vec(),
            frequency: self.frequency[r.clone()].to_vec(),
            amplitude: self.amplitude[r.clone()].to_vec(),
            offset: self.offset[r].to_vec(),
        }
    }
}
