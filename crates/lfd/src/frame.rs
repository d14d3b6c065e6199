//! Object frames with a position and an orientation, as task-parameterised GMMs use them
//! (Calinon 2016, "A tutorial on task-parameterized movement learning and retrieval"): frame
//! n is a rotation `R_n` and an offset `b_n`. A demonstration is expressed in the frame's
//! local coordinates, `c = R_n^T (x - b_n)`; a GMR output of the frame, mean `m` and covariance
//! `S` in those coordinates, is mapped into the world as `R_n m + b_n` and `R_n S R_n^T` before
//! `task` multiplies the frames' Gaussians together.
//!
//! An orientation is an angle in radians, counter-clockwise from the x axis in 2D; in 3D the
//! same angle turns the x-y plane about the z axis (a yaw), which is all the demonstration
//! formats carry. With angle 0 the rotation is the identity exactly (`cos 0 = 1`, `sin 0 = 0`),
//! so [`FramePose::to_world`] and [`FramePose::to_local`] then return their input bit for bit:
//! a translation-only frame is an oriented frame that never turns.

/// A frame's pose: rotation `R` (row-major `dims x dims`) and offset `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FramePose {
    dims: usize,
    rotation: [f64; 9],
    offset: [f64; 3],
}

/// The rotation by `angle` radians in the x-y plane, row-major `dims x dims` (2 or 3; in 3D
/// about the z axis), in the first `dims * dims` entries.
pub fn planar_rotation(dims: usize, angle: f64) -> [f64; 9] {
    assert!((2..=3).contains(&dims), "frames have 2 or 3 dimensions, not {dims}");
    let (sin, cos) = angle.sin_cos();
    let mut r = [0.0; 9];
    r[0] = cos;
    r[1] = -sin;
    r[dims] = sin;
    r[dims + 1] = cos;
    if dims == 3 {
        r[8] = 1.0;
    }
    r
}

impl FramePose {
    /// The frame at `offset` (2 or 3 values) turned by `angle` radians in the x-y plane.
    pub fn planar(offset: &[f64], angle: f64) -> Self {
        let dims = offset.len();
        let mut b = [0.0; 3];
        b[..dims].copy_from_slice(offset);
        Self { dims, rotation: planar_rotation(dims, angle), offset: b }
    }

    /// The frame at `offset` with the rotation `rotation` (row-major `dims x dims`, orthonormal
    /// with determinant 1; not checked beyond its size).
    pub fn new(offset: &[f64], rotation: &[f64]) -> Self {
        let dims = offset.len();
        assert!(
            (2..=3).contains(&dims) && rotation.len() == dims * dims,
            "a {dims}-D frame needs a {dims}x{dims} rotation"
        );
        let mut r = [0.0; 9];
        r[..dims * dims].copy_from_slice(rotation);
        let mut b = [0.0; 3];
        b[..dims].copy_from_slice(offset);
        Self { dims, rotation: r, offset: b }
    }

    /// Dimensions of the frame.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// The rotation, row-major `dims x dims`.
    pub fn rotation(&self) -> &[f64] {
        &self.rotation[..self.dims * self.dims]
    }

    /// The offset.
    pub fn offset(&self) -> &[f64] {
        &self.offset[..self.dims]
    }

    /// Maps a local Gaussian (mean `mean`, covariance `covariance` row-major) into the world:
    /// `R mean + b` into `world_mean` and `R covariance R^T` into `world_covariance`.
    pub fn to_world(&self, mean: &[f64], covariance: &[f64], world_mean: &mut [f64], world_covariance: &mut [f64]) {
        let d = self.dims;
        let r = &self.rotation;
        for i in 0..d {
            world_mean[i] = (0..d).map(|k| r[i * d + k] * mean[k]).sum::<f64>() + self.offset[i];
        }
        // R S first, then (R S) R^T.
        let mut rs = [0.0; 9];
        for i in 0..d {
            for j in 0..d {
                rs[i * d + j] = (0..d).map(|k| r[i * d + k] * covariance[k * d + j]).sum();
            }
        }
        for i in 0..d {
            for j in 0..d {
                world_covariance[i * d + j] = (0..d).map(|k| rs[i * d + k] * r[j * d + k]).sum();
            }
        }
    }

    /// Expresses a world point in the frame: `R^T (point - b)` into `local`.
    pub fn to_local(&self, point: &[f64], local: &mut [f64]) {
        let d = self.dims;
        let r = &self.rotation;
        let mut e = [0.0; 3];
        for i in 0..d {
            e[i] = point[i] - self.offset[i];
        }
        for i in 0..d {
            local[i] = (0..d).map(|k| r[k * d + i] * e[k]).sum();
        }
    }
}

/// The angles `angles` (radians) made continuous: each is moved by a multiple of 2 pi to lie
/// within pi of the previous one, so interpolating between neighbours never turns the long way
/// round (a turn from 179 to -179 degrees is 2 degrees, not 358).
pub fn unwrap_angles(angles: &mut [f64]) {
    use std::f64::consts::{PI, TAU};
    for j in 1..angles.len() {
        let step = angles[j] - angles[j - 1];
        if step.abs() > PI {
            angles[j] -= TAU * (step / TAU).round();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gmr_output_is_mapped_as_r_mu_plus_b_and_r_sigma_r_transposed() {
        // By hand, for a quarter turn R = [[0, -1], [1, 0]] and b = (10, 20): the mean (3, 1)
        // goes to (0*3 - 1*1 + 10, 1*3 + 0*1 + 20) = (9, 23); the covariance [[4, 1], [1, 2]]
        // goes to R S R^T = [[2, -1], [-1, 4]] (the axes swap and the correlation flips sign).
        let pose = FramePose::planar(&[10.0, 20.0], std::f64::consts::FRAC_PI_2);
        let (mut m, mut s) = ([0.0; 2], [0.0; 4]);
        pose.to_world(&[3.0, 1.0], &[4.0, 1.0, 1.0, 2.0], &mut m, &mut s);
        let expected_s = [2.0, -1.0, -1.0, 4.0];
        assert!((m[0] - 9.0).abs() < 1e-12 && (m[1] - 23.0).abs() < 1e-12, "{m:?}");
        for (a, b) in s.iter().zip(expected_s) {
            assert!((a - b).abs() < 1e-12, "{s:?}");
        }
        // 30 degrees, worked out with c = cos 30 = sqrt(3)/2, s = 1/2, on S = diag(4, 1) and
        // mu = (2, 0), b = (1, -1): R mu + b = (2c + 1, 2s - 1) = (2.7320508, 0);
        // R S R^T = [[4c^2 + s^2, 3cs], [3cs, 4s^2 + c^2]] = [[3.25, 1.2990381], [1.2990381, 1.75]].
        let pose = FramePose::planar(&[1.0, -1.0], 30f64.to_radians());
        pose.to_world(&[2.0, 0.0], &[4.0, 0.0, 0.0, 1.0], &mut m, &mut s);
        let c = 3f64.sqrt() / 2.0;
        assert!((m[0] - (2.0 * c + 1.0)).abs() < 1e-12 && m[1].abs() < 1e-12, "{m:?}");
        for (a, b) in s.iter().zip([3.25, 3.0 * c * 0.5, 3.0 * c * 0.5, 1.75]) {
            assert!((a - b).abs() < 1e-12, "{s:?}");
        }
    }

    #[test]
    fn in_3d_the_angle_turns_about_z_and_leaves_z_alone() {
        // A quarter turn about z: x goes to y, y to -x, z stays; the z variance and its
        // covariance with x move with x.
        let pose = FramePose::planar(&[0.0, 0.0, 5.0], std::f64::consts::FRAC_PI_2);
        let (mut m, mut s) = ([0.0; 3], [0.0; 9]);
        let cov = [1.0, 0.0, 0.5, 0.0, 2.0, 0.0, 0.5, 0.0, 3.0];
        pose.to_world(&[1.0, 0.0, 1.0], &cov, &mut m, &mut s);
        let expected_m = [0.0, 1.0, 6.0];
        let expected_s = [2.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.0, 0.5, 3.0];
        for (a, b) in m.iter().zip(expected_m) {
            assert!((a - b).abs() < 1e-12, "{m:?}");
        }
        for (a, b) in s.iter().zip(expected_s) {
            assert!((a - b).abs() < 1e-12, "{s:?}");
        }
    }

    #[test]
    fn angle_zero_maps_exactly_and_to_local_undoes_to_world() {
        // At angle 0 the mapping is a pure translation, bit for bit; at any angle, expressing
        // the world mean back in the frame gives the local mean.
        let (mean, cov) = ([0.3, -7.1], [2.5, 0.25, 0.25, 0.75]);
        let (mut m, mut s) = ([0.0; 2], [0.0; 4]);
        FramePose::planar(&[4.0, 5.0], 0.0).to_world(&mean, &cov, &mut m, &mut s);
        assert_eq!(m, [0.3 + 4.0, -7.1 + 5.0]);
        assert_eq!(s, cov);
        let mut local = [0.0; 2];
        FramePose::planar(&[4.0, 5.0], 0.0).to_local(&[1.5, 2.5], &mut local);
        assert_eq!(local, [1.5 - 4.0, 2.5 - 5.0]);
        for angle in [0.4, 2.0, -2.9] {
            let pose = FramePose::planar(&[4.0, 5.0], angle);
            pose.to_world(&mean, &cov, &mut m, &mut s);
            pose.to_local(&m, &mut local);
            assert!((local[0] - mean[0]).abs() < 1e-12 && (local[1] - mean[1]).abs() < 1e-12);
        }
    }

    #[test]
    fn unwrapped_angles_turn_the_short_way() {
        // 179 then -179 degrees is a 2-degree turn; unwrapped the second becomes 181.
        let mut a = [179f64.to_radians(), (-179f64).to_radians(), (-170f64).to_radians()];
        unwrap_angles(&mut a);
        assert!((a[1].to_degrees() - 181.0).abs() < 1e-9 && (a[2].to_degrees() - 190.0).abs() < 1e-9, "{a:?}");
    }
}
