//! The signed-area term (conventions §4): E_area = (1/m) Σₖ ((aₖ(X) − aₖ(Q)) / aₖ(Q))², with signed
//! areas aₖ and triangles oriented so that aₖ(Q) > 0; a flipped triangle costs more than a
//! squashed one.
//!
//! Gradient: for aₖ = ½ u × v with u = x_j − x_i, v = x_l − x_i:
//! ∂a/∂x_j = ½ (v_y, −v_x), ∂a/∂x_l = ½ (−u_y, u_x), ∂a/∂x_i = −(∂a/∂x_j + ∂a/∂x_l);
//! each scaled by (2/m)(aₖ − aₖ(Q))/aₖ(Q)².
//!
//! In space, the face-area term E_area = (1/m) Σₖ ((aₖ(X) − aₖ(Q)) / aₖ(Q))², over the mesh's m faces,
//! with UNSIGNED areas aₖ = ½‖nₖ‖, nₖ = (x_j − x_i) × (x_l − x_i): a face in space has no
//! orientation of its own (the signed volume term guards against inversion instead).
//!
//! Gradient: with n̂ = n/‖n‖, u = x_j − x_i, v = x_l − x_i:
//! ∂a/∂x_j = ½ v × n̂, ∂a/∂x_l = ½ n̂ × u, ∂a/∂x_i = −(∂a/∂x_j + ∂a/∂x_l) (0 for a
//! zero-area face, where a is not differentiable); each scaled by (2/m)(aₖ − aₖ(Q))/aₖ(Q)².

use std::marker::PhantomData;

use glam::{DVec2, DVec3};

use crate::math::dim::Triangle;
use crate::math::dim::{Dim, Plane, Space};
use crate::math::geometry::signed_area;
use crate::math::point::Point;

/// E_area for one target.
#[derive(Clone, Debug)]
pub struct AreaTerm<D: Dim = Plane> {
    /// The triangles (i, j, l), positively oriented on the target.
    pub(super) triangles: Vec<[u32; 3]>,
    /// 1/aₖ(Q).
    inv_areas: Vec<f64>,
    /// The dimension (plane or space).
    dim: PhantomData<D>,
}

impl AreaTerm<Plane> {
    /// Records the target's signed areas (expected positive).
    pub fn new(target: &[DVec2], triangles: &[Triangle]) -> AreaTerm<Plane> {
        let inv_areas = triangles
            .iter()
            .map(|t| 1.0 / signed_area(target[t[0]], target[t[1]], target[t[2]]))
            .collect();
        AreaTerm {
            triangles: triangles.iter().map(|t| t.map(|i| i as u32)).collect(),
            inv_areas,
            dim: PhantomData,
        }
    }

    /// The number of triangles m.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// True when there are no triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// Triangle `k`'s vertices, its squared relative error and that error²'s gradient with
    /// respect to each of its three vertices.
    #[inline(always)]
    pub fn element(&self, k: usize, x: &[DVec2]) -> ([usize; 3], f64, [DVec2; 3]) {
        let (t, value, g, _) = self.element_with_area(k, x);
        (t, value, g)
    }

    /// [`element`](AreaTerm::element) and twice the triangle's signed area 2aₖ(X) (in the
    /// term's orientation), which the energy's pass reuses to watch for inversions.
    #[inline(always)]
    pub fn element_with_area(&self, k: usize, x: &[DVec2]) -> ([usize; 3], f64, [DVec2; 3], f64) {
        let t = self.triangles[k].map(|i| i as usize);
        let inv = self.inv_areas[k];
        let (u, v) = (x[t[1]] - x[t[0]], x[t[2]] - x[t[0]]);
        let doubled = u.x * v.y - u.y * v.x;
        let rel = 0.5 * doubled * inv - 1.0;
        // d(rel²)/da = 2 rel / a₀, times da/dx (whose ½ cancels the 2).
        let c = rel * inv;
        let gj = DVec2::new(v.y, -v.x) * c;
        let gl = DVec2::new(-u.y, u.x) * c;
        (t, rel * rel, [-(gj + gl), gj, gl], doubled)
    }

    /// Twice the signed area of triangle `k` on `x`, in the term's orientation.
    #[inline(always)]
    pub fn doubled_area(&self, k: usize, x: &[DVec2]) -> f64 {
        let t = self.triangles[k].map(|i| i as usize);
        let (u, v) = (x[t[1]] - x[t[0]], x[t[2]] - x[t[0]]);
        u.x * v.y - u.y * v.x
    }

    /// The smallest α in (0, `cap`] at which triangle `k` would invert at X − αD (`dir` = D):
    /// reach zero area if positively oriented at X, or grow more inverted if it is not
    /// ([`crate::math::roots::first_loss`]); `None` if neither happens. Twice its area
    /// 2a(α) = c₀ − α(u × d_v + d_u × v) + α² d_u × d_v is a quadratic.
    #[inline]
    pub fn first_inversion(&self, k: usize, x: &[DVec2], dir: &[DVec2], cap: f64) -> Option<f64> {
        let t = self.triangles[k].map(|i| i as usize);
        let (u, v) = (x[t[1]] - x[t[0]], x[t[2]] - x[t[0]]);
        let (du, dv) = (dir[t[1]] - dir[t[0]], dir[t[2]] - dir[t[0]]);
        let c0 = u.perp_dot(v);
        let c1 = -(u.perp_dot(dv) + du.perp_dot(v));
        let c2 = du.perp_dot(dv);
        crate::math::roots::first_loss([c0, c1, c2, 0.0], cap)
    }

    /// E_area(X).
    pub fn value(&self, x: &[DVec2]) -> f64 {
        super::element_mean(self.len(), |k| self.element(k, x).1)
    }

    /// ∇E_area(X) (the reference implementation).
    pub fn gradient(&self, x: &[DVec2]) -> Vec<DVec2> {
        super::element_mean_gradient(x.len(), self.len(), |k| {
            let (t, _, g) = self.element(k, x);
            (t, g)
        })
    }
}

impl AreaTerm<Space> {
    /// Records the target's face areas (expected > 0: the pair rejects degenerate faces).
    pub fn new(target: &[DVec3], faces: &[Triangle]) -> AreaTerm<Space> {
        AreaTerm {
            triangles: faces.iter().map(|t| t.map(|i| i as u32)).collect(),
            inv_areas: faces
                .iter()
                .map(|&t| 1.0 / DVec3::triangle_area(target, t))
                .collect(),
            dim: PhantomData,
        }
    }

    /// The number of faces m.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// True when there are no faces.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// Face `k`'s vertices, its squared relative error and that error²'s gradient with respect
    /// to each of its three vertices.
    #[inline(always)]
    pub fn element(&self, k: usize, x: &[DVec3]) -> ([usize; 3], f64, [DVec3; 3]) {
        let t = self.triangles[k].map(|i| i as usize);
        let inv = self.inv_areas[k];
        let (u, v) = (x[t[1]] - x[t[0]], x[t[2]] - x[t[0]]);
        let n = u.cross(v);
        let len = n.length();
        let rel = 0.5 * len * inv - 1.0;
        if len == 0.0 {
            return (t, rel * rel, [DVec3::ZERO; 3]);
        }
        // d(rel²)/da = 2 rel / a₀, times da/dx (whose ½ cancels the 2), over ‖n‖ for n̂.
        let nc = n * (rel * inv / len);
        let gj = v.cross(nc);
        let gl = nc.cross(u);
        (t, rel * rel, [-(gj + gl), gj, gl])
    }

    /// E_area(X).
    pub fn value(&self, x: &[DVec3]) -> f64 {
        super::element_mean(self.len(), |k| self.element(k, x).1)
    }

    /// ∇E_area(X) (the reference implementation).
    pub fn gradient(&self, x: &[DVec3]) -> Vec<DVec3> {
        super::element_mean_gradient(x.len(), self.len(), |k| {
            let (t, _, g) = self.element(k, x);
            (t, g)
        })
    }
}

#[cfg(test)]
mod plane_tests {
    use super::*;
    use crate::method::energy::testing::{gradient_error, mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let (target, x, triangles) = mesh();
        let term = AreaTerm::<Plane>::new(&target, &triangles);
        let grad = term.gradient(&x);
        assert!(gradient_error(&x, &grad, |y| term.value(y)) < 1e-6);
    }

    #[test]
    fn a_mirror_image_costs_four_per_triangle() {
        let (target, _, triangles) = mesh();
        let term = AreaTerm::<Plane>::new(&target, &triangles);
        // Mirroring negates every signed area: relative error −2, squared 4.
        let x: Vec<DVec2> = target.iter().map(|q| DVec2::new(-q.x, q.y)).collect();
        assert!((term.value(&x) - 4.0).abs() < 1e-12);
        // A rotation keeps every area.
        let r = crate::math::map2::rotation(0.8);
        let y: Vec<DVec2> = target.iter().map(|q| r * *q).collect();
        assert!(term.value(&y) < 1e-24);
    }
}

#[cfg(test)]
mod space_tests {
    use super::*;
    use crate::method::energy::testing::{gradient_error, mesh3 as mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let m = mesh();
        let term = AreaTerm::<Space>::new(&m.target, &m.faces);
        let grad = term.gradient(&m.x);
        let err = gradient_error(&m.x, &grad, |y| term.value(y));
        assert!(err < 1e-6, "{err}");
    }

    #[test]
    fn areas_are_unsigned_and_scale_quadratically() {
        let m = mesh();
        let term = AreaTerm::<Space>::new(&m.target, &m.faces);
        // A mirror image keeps every unsigned area; doubling quadruples them (error 3, squared 9).
        let mirrored: Vec<DVec3> = m
            .target
            .iter()
            .map(|q| *q * DVec3::new(-1.0, 1.0, 1.0))
            .collect();
        assert!(term.value(&mirrored) < 1e-24);
        let doubled: Vec<DVec3> = m.target.iter().map(|q| *q * 2.0).collect();
        assert!((term.value(&doubled) - 9.0).abs() < 1e-12);
    }
}
