//! The pinhole camera of the `video` task.

use glam::{Quat, Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// A pinhole camera. It looks along its local −Z with local +Y up; image `v`
/// grows downwards.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Focal length, pixels.
    pub focal: f32,
    /// Principal point, pixels.
    pub principal: Vec2,
    /// Image width and height, pixels.
    pub size: [u32; 2],
    /// Camera centre in world space, metres.
    pub position: Vec3,
    /// Camera-to-world rotation.
    pub rotation: Quat,
}

impl Camera {
    /// BENCHMARKS.md: f = 1000 px, principal point (960, 540), 1920×1080, at
    /// (0, 1.2, 8) m looking toward −Z.
    pub fn benchmark() -> Camera {
        Camera {
            focal: 1000.0,
            principal: Vec2::new(960.0, 540.0),
            size: [1920, 1080],
            position: Vec3::new(0.0, 1.2, 8.0),
            rotation: Quat::IDENTITY,
        }
    }

    /// World point → camera space (metres; in front of the camera means `z < 0`).
    pub fn to_camera(&self, p: Vec3) -> Vec3 {
        self.rotation.inverse() * (p - self.position)
    }

    /// Depth of a world point in front of the camera, metres (negative: behind).
    pub fn depth(&self, p: Vec3) -> f32 {
        -self.to_camera(p).z
    }

    /// Projects a world point to pixels; `None` when it is not in front of the camera.
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        let c = self.to_camera(p);
        let d = -c.z;
        if d <= 1e-6 {
            return None;
        }
        Some(Vec2::new(
            self.principal.x + self.focal * c.x / d,
            self.principal.y - self.focal * c.y / d,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projects_hand_computed_points() {
        let cam = Camera::benchmark();
        // A point straight ahead at camera height lands on the principal point.
        let p = cam.project(Vec3::new(0.0, 1.2, 0.0)).unwrap();
        assert!((p - Vec2::new(960.0, 540.0)).length() < 1e-4);
        // 1 m to the right and 1 m up, 8 m away: 125 px right and 125 px up.
        let p = cam.project(Vec3::new(1.0, 2.2, 0.0)).unwrap();
        assert!((p - Vec2::new(1085.0, 415.0)).length() < 1e-3);
        // Behind the camera.
        assert!(cam.project(Vec3::new(0.0, 1.2, 9.0)).is_none());
    }
}
