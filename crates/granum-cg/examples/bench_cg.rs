//! Times the per-snapshot sums of the reference case:
//! `cargo run --release -p granum-cg --example bench_cg [particles contacts threads repeats]`.
fn main() {
    let a: Vec<usize> = std::env::args()
        .skip(1)
        .map(|s| s.parse().expect("integer argument"))
        .collect();
    let np = a.first().copied().unwrap_or(20_000);
    let nc = a.get(1).copied().unwrap_or(50_000);
    let th = a.get(2).copied().unwrap_or(1);
    let rep = a.get(3).copied().unwrap_or(10);
    let r = granum_cg::bench::bench_reference(np, nc, th, rep).expect("bench");
    println!(
        "{} particles, {} contacts, {} grid points, {} thread(s): {:.2} ms per snapshot",
        r.n_particles,
        r.n_contacts,
        r.n_points,
        r.threads,
        r.seconds_per_snapshot * 1e3
    );
}
