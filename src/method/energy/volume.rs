//! The signed-volume term of tetrisation's tetrahedra:
//! E_volume = (1/|𝒯|) Σₜ ((vₜ(X) − vₜ(Q̂)) / vₜ(Q̂))², vₜ = det[x₁ − x₀, x₂ − x₀, x₃ − x₀] / 6
//! SIGNED, so an inverted tetrahedron (the surface folding through itself, or a ghost crossing
//! its face) costs more than a squashed one — the 3D counterpart of the 2D signed-area term.
//!
//! Gradient: with eₖ = xₖ − x₀, ∂v/∂x₁ = (e₂ × e₃)/6, ∂v/∂x₂ = (e₃ × e₁)/6,
//! ∂v/∂x₃ = (e₁ × e₂)/6, ∂v/∂x₀ = −(the sum); each scaled by (2/|𝒯|)(vₜ − vₜ(Q̂))/vₜ(Q̂)².

use glam::DVec3;

use crate::mesh::tetrise::{Tet, signed_volume};

/// E_volume for one extended target.
#[derive(Clone, Debug)]
pub struct VolumeTerm {
    /// The tetrahedra (indices into the extended vertex list).
    pub(super) tets: Vec<[u32; 4]>,
    /// 1/vₜ(Q̂).
    inv_volumes: Vec<f64>,
}

impl VolumeTerm {
    /// Records the extended target's signed volumes (positive for a tetrisation of a coherently
    /// oriented mesh; a negative one is kept, so its sign is what the term preserves).
    pub fn new(target: &[DVec3], tets: &[Tet]) -> VolumeTerm {
        VolumeTerm {
            tets: tets.iter().map(|t| t.map(|i| i as u32)).collect(),
            inv_volumes: tets
                .iter()
                .map(|&t| 1.0 / signed_volume(target, t))
                .collect(),
        }
    }

    /// The number of tetrahedra |𝒯|.
    pub fn len(&self) -> usize {
        self.tets.len()
    }

    /// True when there are no tetrahedra.
    pub fn is_empty(&self) -> bool {
        self.tets.is_empty()
    }

    /// Tetrahedron `t`'s vertices, its squared relative error and that error²'s gradient with
    /// respect to each of its four vertices.
    #[inline(always)]
    pub fn element(&self, t: usize, x: &[DVec3]) -> ([usize; 4], f64, [DVec3; 4]) {
        let (v, value, g, _) = self.element_with_volume(t, x);
        (v, value, g)
    }

    /// [`element`](VolumeTerm::element) and six times the tetrahedron's signed volume 6vₜ(X),
    /// which the energy's pass reuses to watch for inversions.
    #[inline(always)]
    pub fn element_with_volume(&self, t: usize, x: &[DVec3]) -> ([usize; 4], f64, [DVec3; 4], f64) {
        let v = self.tets[t].map(|i| i as usize);
        let inv = self.inv_volumes[t];
        let x0 = x[v[0]];
        let (e1, e2, e3) = (x[v[1]] - x0, x[v[2]] - x0, x[v[3]] - x0);
        let c23 = e2.cross(e3);
        let det = e1.dot(c23);
        let rel = det * inv / 6.0 - 1.0;
        // d(rel²)/dv = 2 rel / v₀, times dv/dx = (cross)/6.
        let c = rel * inv / 3.0;
        let (g1, g2, g3) = (c23 * c, e3.cross(e1) * c, e1.cross(e2) * c);
        (v, rel * rel, [-(g1 + g2 + g3), g1, g2, g3], det)
    }

    /// Six times the signed volume of tetrahedron `t` on `x`.
    #[inline(always)]
    pub fn six_volume(&self, t: usize, x: &[DVec3]) -> f64 {
        let v = self.tets[t].map(|i| i as usize);
        let x0 = x[v[0]];
        (x[v[1]] - x0).dot((x[v[2]] - x0).cross(x[v[3]] - x0))
    }

    /// The smallest α in (0, `cap`] at which tetrahedron `t` would invert at X − αD (`dir` =
    /// D): reach zero volume if oriented as on the target at X, or grow more inverted if not
    /// ([`crate::math::roots::first_loss`]); `None` if neither happens. With edge columns Aᵢ = x_i − x_0 and Bᵢ = −(d_i − d_0),
    /// det(A + αB) = det A + α Σ det(A with one column of B) + α² Σ det(B with one column of
    /// A) + α³ det B is a cubic.
    #[inline]
    pub fn first_inversion(&self, t: usize, x: &[DVec3], dir: &[DVec3], cap: f64) -> Option<f64> {
        let v = self.tets[t].map(|i| i as usize);
        let sign = self.inv_volumes[t].signum();
        let a = [1, 2, 3].map(|i| x[v[i]] - x[v[0]]);
        let b = [1, 2, 3].map(|i| dir[v[0]] - dir[v[i]]);
        let det = |p: DVec3, q: DVec3, r: DVec3| p.dot(q.cross(r));
        let c0 = det(a[0], a[1], a[2]);
        let c1 = det(b[0], a[1], a[2]) + det(a[0], b[1], a[2]) + det(a[0], a[1], b[2]);
        let c2 = det(a[0], b[1], b[2]) + det(b[0], a[1], b[2]) + det(b[0], b[1], a[2]);
        let c3 = det(b[0], b[1], b[2]);
        crate::math::roots::first_loss([sign * c0, sign * c1, sign * c2, sign * c3], cap)
    }

    /// E_volume(X).
    pub fn value(&self, x: &[DVec3]) -> f64 {
        super::element_mean(self.len(), |t| self.element(t, x).1)
    }

    /// ∇E_volume(X) (the reference implementation).
    pub fn gradient(&self, x: &[DVec3]) -> Vec<DVec3> {
        super::element_mean_gradient(x.len(), self.len(), |t| {
            let (v, _, g) = self.element(t, x);
            (v, g)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::energy::testing::{gradient_error, mesh3 as mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let m = mesh();
        let term = VolumeTerm::new(&m.target, &m.tets);
        let grad = term.gradient(&m.x);
        let err = gradient_error(&m.x, &grad, |y| term.value(y));
        assert!(err < 1e-6, "{err}");
    }

    #[test]
    fn a_mirror_image_costs_four_per_tetrahedron() {
        let m = mesh();
        let term = VolumeTerm::new(&m.target, &m.tets);
        // Mirroring negates every signed volume: relative error −2, squared 4.
        let mirrored: Vec<DVec3> = m
            .target
            .iter()
            .map(|q| *q * DVec3::new(-1.0, 1.0, 1.0))
            .collect();
        assert!((term.value(&mirrored) - 4.0).abs() < 1e-12);
        let r = glam::DMat3::from_axis_angle(DVec3::new(0.3, 1.0, -0.4).normalize(), 1.1);
        let turned: Vec<DVec3> = m.target.iter().map(|q| r * *q).collect();
        assert!(term.value(&turned) < 1e-24);
    }
}
