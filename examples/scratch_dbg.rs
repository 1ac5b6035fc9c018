use shapemorph::{builtin::bent_bar, energy::*, simulate::*};
use glam::DVec2;
fn main() {
    let pair = bent_bar(200, 180.0).unwrap();
    let norm = Normalisation::of(pair.target());
    let q = norm.forward(pair.target());
    let x = norm.forward(pair.source());
    let tris = oriented_on(&q, pair.triangles());
    let w = Weights{shape:0.0,edge:0.0,area:0.0,centroid:1.0};
    let mut e = Energy::new(&q, &tris, w);
    let mut g = vec![DVec2::ZERO; x.len()];
    e.evaluate(&x, Some(&mut g));
    let r = CentroidTerm::new(&q).gradient(&x);
    println!("g0 {} r0 {} g1 {} r1 {}", g[0], r[0], g[1], r[1]);
    println!("sum g {} sum r {}", g.iter().copied().sum::<DVec2>(), r.iter().copied().sum::<DVec2>());
    let n = x.len() as f64;
    let c = shapemorph::geometry::centroid(&x);
    let t = CentroidTerm::new(&q);
    let dirs: Vec<DVec2> = (0..x.len()).map(|i| t.element(i, x[i]-c).1).collect();
    let md = dirs.iter().copied().sum::<DVec2>() / n;
    check_sum(&dirs);
    println!("manual g0 {} sumdir {}", (dirs[0]-md)*(2.0/n), md*n);
}
#[allow(dead_code)]
fn _x() {}
#[allow(dead_code)]
pub fn check_sum(dirs: &[DVec2]) {
    let s = shapemorph::parallel::sum_chunks_from(DVec2::ZERO, dirs.len(), |r| r.fold(DVec2::ZERO, |a, i| a + dirs[i]));
    println!("chunked {s}");
}
