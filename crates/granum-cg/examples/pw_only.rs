use granum_cg::*;
fn main() {
    let g = Grid::study_default();
    let k = Gaussian::new(1.0).unwrap();
    let (p, _) = bench::synthetic_snapshot(20000, 0, 42);
    let mut pw = PointWeights::new();
    let mut n = 0;
    for _ in 0..20 {
        for q in &p {
            k.point_weights(&g, g.project(q.pos), &mut pw);
            n += pw.len();
        }
    }
    println!("{n}");
}
