use shapemorph::{builtin::bent_bar, energy::*, simulate::*, procrustes::procrustes_distance};
use glam::DVec2;
use std::time::Instant;
fn main() { let pool = rayon::ThreadPoolBuilder::new().build().unwrap(); pool.install(main2); }
fn main2() {
    let cells: u32 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(500);
    let pair = bent_bar(cells, 180.0).unwrap();
    let norm = Normalisation::of(pair.target());
    let q = norm.forward(pair.target());
    let x = norm.forward(pair.source());
    let tris = oriented_on(&q, pair.triangles());
    let n = x.len();
    println!("n = {n}");
    let mut g = vec![DVec2::ZERO; n];
    let reps = 200;
    for (name, w) in [("none", Weights{shape:1e-30,edge:0.0,area:0.0,centroid:0.0}), ("shape", Weights{shape:1.0,edge:0.0,area:0.0,centroid:0.0}),("edge", Weights{shape:0.0,edge:1.0,area:0.0,centroid:0.0}),("area", Weights{shape:0.0,edge:0.0,area:1.0,centroid:0.0}),("centroid", Weights{shape:0.0,edge:0.0,area:0.0,centroid:1.0}), ("all", Weights::default())] {
        let mut e = Energy::new(&q, &tris, w);
        let t = Instant::now(); for _ in 0..reps { std::hint::black_box(e.evaluate(&x, Some(&mut g))); } println!("{name} {:?}", t.elapsed()/reps);
    }
    let t = Instant::now(); for _ in 0..reps { std::hint::black_box(procrustes_distance(&x, &q)); } println!("procrustes {:?}", t.elapsed()/reps);
}
