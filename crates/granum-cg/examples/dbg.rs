use granum_cg::*;
fn main() {
    let g = Gaussian::new(1.0).unwrap();
    let d = Domain {
        lo: [-5.01, 0.0, -5.01],
        hi: [5.01, 1.0, 5.01],
    };
    let grid = Grid::new(&XZ, d, [501, 1, 501]).unwrap();
    let mut pw = PointWeights::new();
    let x = [0.0123, 0.0, -0.0377];
    g.point_weights(&grid, [0.0; 3], &mut pw);
    g.point_weights(&grid, x, &mut pw);
    let mut pg = PointWeights::new();
    granum_cg::kernel::point_weights_generic(&g, &grid, x, &mut pg);
    println!("{} {}", pw.len(), pg.len());
    let s1: f64 = pw.entries().iter().map(|e| e.phi).sum();
    let s2: f64 = pg.entries().iter().map(|e| e.phi).sum();
    println!("{} {}", s1 * 0.0004, s2 * 0.0004);
    let mut a: Vec<u32> = pw.entries().iter().map(|e| e.idx).collect();
    let b: Vec<u32> = pg.entries().iter().map(|e| e.idx).collect();
    a.sort();
    for i in &b {
        if a.binary_search(i).is_err() {
            println!("missing {:?}", grid.position(*i as usize));
            break;
        }
    }
}
