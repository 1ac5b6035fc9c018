use shapemorph::{builtin::bent_bar, energy::*, simulate::Normalisation, procrustes::procrustes_distance};
use glam::DVec2;
use std::time::Instant;
fn main() {
    let pair = bent_bar(500, 180.0).unwrap();
    let norm = Normalisation::of(pair.target());
    let q = norm.forward(pair.target());
    let x = norm.forward(pair.source());
    let tris = shapemorph::simulate::oriented_on(&q, pair.triangles());
    let n = x.len();
    let mut g = vec![DVec2::ZERO; n];
    let reps = 200;
    let shape = ShapeTerm::new(&q);
    let mut edge = EdgeTerm::new(&q, &tris);
    let mut area = AreaTerm::new(&q, &tris);
    let cen = CentroidTerm::new(&q);
    let t = Instant::now(); for _ in 0..reps { shape.add_gradient(&x, 1.0, &mut g); } println!("shape {:?}", t.elapsed()/reps);
    let t = Instant::now(); for _ in 0..reps { edge.add_gradient(&x, 1.0, &mut g); } println!("edge {:?}", t.elapsed()/reps);
    let t = Instant::now(); for _ in 0..reps { area.add_gradient(&x, 1.0, &mut g); } println!("area {:?}", t.elapsed()/reps);
    let t = Instant::now(); for _ in 0..reps { cen.add_gradient(&x, 1.0, &mut g); } println!("centroid {:?}", t.elapsed()/reps);
    let t = Instant::now(); for _ in 0..reps { std::hint::black_box(procrustes_distance(&x, &q)); } println!("procrustes {:?}", t.elapsed()/reps);
    let t = Instant::now(); for _ in 0..reps { g.fill(DVec2::ZERO); } println!("fill {:?}", t.elapsed()/reps);
    println!("threads {}", rayon::current_num_threads());
}
