//! Three-component vectors side by side in packed lanes, for the tangent code's hot loops: each
//! step is one packed operation for up to four vectors. Packed IEEE arithmetic rounds every lane as
//! the scalar operation would, and each method keeps its scalar counterpart's order of operations,
//! so a lane's bits are the scalar code's bits.

use glam::Vec4;

/// A vector as MikkTSpace's code computes with it: plain `f32` components.
pub(super) type V3 = [f32; 3];

/// Up to four vectors, one per lane of each component.
#[derive(Clone, Copy)]
pub(super) struct Lanes {
    pub(super) x: Vec4,
    pub(super) y: Vec4,
    pub(super) z: Vec4,
}

impl Lanes {
    /// Three vectors in lanes 0–2 (lane 3 zero).
    pub(super) fn of(v: [V3; 3]) -> Self {
        let lane = |c: usize| Vec4::new(v[0][c], v[1][c], v[2][c], 0.0);
        Lanes { x: lane(0), y: lane(1), z: lane(2) }
    }

    /// Lane k takes lane k + `BY` (of the three): one shuffle per component.
    pub(super) fn rotated<const BY: usize>(self) -> Self {
        use glam::Vec4Swizzles;
        let turn = |v: Vec4| if BY == 1 { v.yzxw() } else { v.zxyw() };
        Lanes { x: turn(self.x), y: turn(self.y), z: turn(self.z) }
    }

    pub(super) fn splat(v: V3) -> Self {
        Lanes { x: Vec4::splat(v[0]), y: Vec4::splat(v[1]), z: Vec4::splat(v[2]) }
    }

    pub(super) fn dot(self, b: Lanes) -> Vec4 {
        self.x * b.x + self.y * b.y + self.z * b.z
    }

    pub(super) fn sub(self, b: Lanes) -> Lanes {
        Lanes { x: self.x - b.x, y: self.y - b.y, z: self.z - b.z }
    }

    pub(super) fn scaled(self, k: Vec4) -> Lanes {
        Lanes { x: self.x * k, y: self.y * k, z: self.z * k }
    }

    /// `self` without its component along the unit normals `n`.
    pub(super) fn project(self, n: Lanes) -> Lanes {
        let d = n.dot(self);
        Lanes { x: self.x - d * n.x, y: self.y - d * n.y, z: self.z - d * n.z }
    }

    /// MikkTSpace's normalisation (`mikk::normalized_unless_tiny` per lane): scaled by the
    /// reciprocal of the length, or kept as it is where every component is zero or subnormal.
    pub(super) fn normalized_unless_tiny(self) -> Lanes {
        let k = self.dot(self).sqrt().recip();
        let tiny = Vec4::splat(f32::MIN_POSITIVE);
        let keep = !(self.x.abs().cmpgt(tiny) | self.y.abs().cmpgt(tiny) | self.z.abs().cmpgt(tiny));
        Lanes {
            x: Vec4::select(keep, self.x, k * self.x),
            y: Vec4::select(keep, self.y, k * self.y),
            z: Vec4::select(keep, self.z, k * self.z),
        }
    }

    /// glam's `Vec3::normalize_or_zero` per lane: scaled by the reciprocal of the length, or zero
    /// where that reciprocal is not finite and positive.
    pub(super) fn normalize_or_zero(self) -> Lanes {
        let rcp = Vec4::ONE / self.dot(self).sqrt();
        let keep = rcp.is_finite_mask() & rcp.cmpgt(Vec4::ZERO);
        Lanes {
            x: Vec4::select(keep, self.x * rcp, Vec4::ZERO),
            y: Vec4::select(keep, self.y * rcp, Vec4::ZERO),
            z: Vec4::select(keep, self.z * rcp, Vec4::ZERO),
        }
    }

    pub(super) fn lane(self, k: usize) -> V3 {
        [self.x[k], self.y[k], self.z[k]]
    }
}
