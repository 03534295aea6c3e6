use granum_cg::*;
use std::time::Instant;
fn main() {
    let (_p, c) = bench::synthetic_snapshot(1000, 50000, 42);
    let g = Grid::study_default();
    let k = Gaussian::new(1.0).unwrap();
    let mut lw = LineWeights::new();
    let segs: Vec<Segment> = c
        .iter()
        .map(|ct| Segment {
            a: g.project(ct.segment_start()),
            b: g.project(ct.x_p),
            normal: g.project(ct.normal),
            contact_point: g.project(ct.contact_point),
        })
        .collect();
    for _ in 0..3 {
        let t = Instant::now();
        let mut n = 0usize;
        for s in &segs {
            k.line_weights(&g, s, &mut lw);
            n += lw.len();
        }
        let el = t.elapsed().as_secs_f64();
        println!(
            "line_weights only: {:.1} ms, {:.2} ns/entry, {:.1} entries/contact",
            el * 1e3,
            el * 1e9 / n as f64,
            n as f64 / segs.len() as f64
        );
    }
    let (p, _) = bench::synthetic_snapshot(20000, 0, 42);
    let mut pw = PointWeights::new();
    for _ in 0..3 {
        let t = Instant::now();
        let mut n = 0;
        for q in &p {
            k.point_weights(&g, g.project(q.pos), &mut pw);
            n += pw.len();
        }
        let el = t.elapsed().as_secs_f64();
        println!("point_weights only: {:.1} ms, {:.2} ns/entry", el * 1e3, el * 1e9 / n as f64);
    }
    let tab = granum_cg::special::ErfTable::get();
    let t = Instant::now();
    let mut s = 0.0;
    for i in 0..10_400_000 {
        s += tab.erf(-3.0 + i as f64 * 5e-7);
    }
    println!("10.4M erf: {:.1} ms {}", t.elapsed().as_secs_f64() * 1e3, s);
}
#[allow(dead_code)]
fn unused() {}
