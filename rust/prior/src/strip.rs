//! A picture strip of a motion: stick figures side by side, every `step`
//! frames, seen from the side of the first frame's heading (PNG, plotters).

use std::path::Path;

use glam::{Quat, Vec3};
use phasemp_motion::rotation::heading_angle;
use phasemp_motion::Motion;
use plotters::prelude::*;

use crate::error::{PriorError, Result};

/// Horizontal distance between figures, metres.
const SPACING: f32 = 0.9;
/// Pixels per metre.
const SCALE: f32 = 120.0;

/// Draws frames `0, step, 2·step, …` of `motion` as stick figures in one row.
/// Each figure stands at its own slot; its pose is drawn relative to its Hips'
/// ground point, in the plane of the first frame's heading (forward to the
/// right, up). Grey line: the ground; red dots: toes below 4 cm.
pub fn draw_strip(motion: &Motion, step: usize, path: &Path) -> Result<()> {
    let frames: Vec<usize> = (0..motion.frames()).step_by(step.max(1)).collect();
    if frames.is_empty() {
        return Err(PriorError::Data(
            "nothing to draw: the motion has no frames".into(),
        ));
    }
    let n = motion.joints();
    let positions = motion.global_positions();
    let first = heading_angle(motion.global_rotations()[0]);
    let to_side = Quat::from_rotation_y(first).inverse();
    let width = ((frames.len() as f32 * SPACING + 0.6) * SCALE) as u32;
    let height = (2.1 * SCALE) as u32;
    let err =
        |e: &dyn std::fmt::Display| PriorError::Data(format!("drawing {}: {e}", path.display()));
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let ground_y = height as i32 - (0.15 * SCALE) as i32;
    root.draw(&PathElement::new(
        vec![(0, ground_y), (width as i32, ground_y)],
        RGBColor(170, 170, 170),
    ))
    .map_err(|e| err(&e))?;
    let toes: Vec<usize> = ["Toes_L", "Toes_R"]
        .iter()
        .filter_map(|t| motion.skeleton.index_of(t))
        .collect();
    for (slot, &t) in frames.iter().enumerate() {
        let p = &positions[t * n..(t + 1) * n];
        let ground = Vec3::new(p[0].x, 0.0, p[0].z);
        let centre = (0.6 + slot as f32 * SPACING) * SCALE;
        let px = |v: Vec3| -> (i32, i32) {
            let s = to_side * (v - ground);
            (
                (centre + s.z * SCALE) as i32,
                ground_y - (s.y * SCALE) as i32,
            )
        };
        for j in 1..n {
            let parent = motion
                .skeleton
                .parent(j)
                .expect("non-root joints have parents");
            let left = motion.skeleton.joints[j].name.ends_with("_L");
            let colour = if left {
                RGBColor(30, 90, 200)
            } else {
                RGBColor(40, 40, 40)
            };
            root.draw(&PathElement::new(
                vec![px(p[parent]), px(p[j])],
                colour.stroke_width(3),
            ))
            .map_err(|e| err(&e))?;
        }
        for &toe in &toes {
            if p[toe].y < phasemp_motion::contacts::CONTACT_HEIGHT {
                root.draw(&Circle::new(px(p[toe]), 4, RGBColor(220, 40, 40).filled()))
                    .map_err(|e| err(&e))?;
            }
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
