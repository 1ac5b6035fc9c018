//! The signed-area term (SPEC §4): E_area = (1/m) Σₖ ((aₖ(X) − aₖ(Q)) / aₖ(Q))², with signed
//! areas aₖ and triangles oriented so that aₖ(Q) > 0; a flipped triangle costs more than a
//! squashed one.
//!
//! Gradient: for aₖ = ½ u × v with u = x_j − x_i, v = x_l − x_i:
//! ∂a/∂x_j = ½ (v_y, −v_x), ∂a/∂x_l = ½ (−u_y, u_x), ∂a/∂x_i = −(∂a/∂x_j + ∂a/∂x_l);
//! each scaled by (2/m)(aₖ − aₖ(Q))/aₖ(Q)².

use glam::DVec2;

use super::Incidence;
use crate::geometry::signed_area;
use crate::pair::Triangle;
use crate::parallel::{sum_chunks, sum_element_chunks};

/// E_area for one target.
#[derive(Clone, Debug)]
pub struct AreaTerm {
    triangles: Vec<Triangle>,
    target_areas: Vec<f64>,
    incidence: Incidence,
    slots: Vec<DVec2>,
}

impl AreaTerm {
    /// Records the target's signed areas (expected positive).
    pub fn new(target: &[DVec2], triangles: &[Triangle]) -> AreaTerm {
        let target_areas = triangles
            .iter()
            .map(|t| signed_area(target[t[0]], target[t[1]], target[t[2]]))
            .collect();
        let owners: Vec<usize> = triangles.iter().flatten().copied().collect();
        AreaTerm {
            incidence: Incidence::new(target.len(), &owners),
            slots: vec![DVec2::ZERO; 3 * triangles.len()],
            triangles: triangles.to_vec(),
            target_areas,
        }
    }

    /// E_area(X).
    pub fn value(&self, x: &[DVec2]) -> f64 {
        let sum = sum_chunks(self.triangles.len(), |r| {
            r.map(|k| {
                let [i, j, l] = self.triangles[k];
                let a0 = self.target_areas[k];
                let rel = (signed_area(x[i], x[j], x[l]) - a0) / a0;
                rel * rel
            })
            .sum::<f64>()
        });
        sum / self.triangles.len() as f64
    }

    /// Adds `weight · ∇E_area(X)` to `out` and returns E_area(X).
    pub fn add_gradient(&mut self, x: &[DVec2], weight: f64, out: &mut [DVec2]) -> f64 {
        let (tris, areas) = (&self.triangles, &self.target_areas);
        let sum = sum_element_chunks(tris.len(), 3, &mut self.slots, |range, slots| {
            let mut sum = 0.0;
            for (k, t) in range.enumerate() {
                let [i, j, l] = tris[t];
                let (u, v) = (x[j] - x[i], x[l] - x[i]);
                let a0 = areas[t];
                let rel = (0.5 * (u.x * v.y - u.y * v.x) - a0) / a0;
                sum += rel * rel;
                // d(rel²)/da = 2 rel / a0, and da/dx as in the module docs (the ½ folded in).
                let c = rel / a0;
                let gj = DVec2::new(v.y, -v.x) * c;
                let gl = DVec2::new(-u.y, u.x) * c;
                slots[3 * k] = -(gj + gl);
                slots[3 * k + 1] = gj;
                slots[3 * k + 2] = gl;
            }
            sum
        });
        let scale = 1.0 / tris.len() as f64;
        self.incidence.gather(&self.slots, weight * scale, out);
        sum / self.triangles.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy::testing::{gradient_error, mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let (target, x, triangles) = mesh();
        let mut term = AreaTerm::new(&target, &triangles);
        let mut grad = vec![DVec2::ZERO; x.len()];
        let value = term.add_gradient(&x, 1.0, &mut grad);
        assert!((value - term.value(&x)).abs() < 1e-15);
        assert!(gradient_error(&x, &grad, |y| term.value(y)) < 1e-6);
    }

    #[test]
    fn a_mirror_image_costs_four_per_triangle() {
        let (target, _, triangles) = mesh();
        let term = AreaTerm::new(&target, &triangles);
        // Mirroring negates every signed area: relative error −2, squared 4.
        let x: Vec<DVec2> = target.iter().map(|q| DVec2::new(-q.x, q.y)).collect();
        assert!((term.value(&x) - 4.0).abs() < 1e-12);
        // A rotation keeps every area.
        let r = crate::map2::rotation(0.8);
        let y: Vec<DVec2> = target.iter().map(|q| r * *q).collect();
        assert!(term.value(&y) < 1e-24);
    }
}
