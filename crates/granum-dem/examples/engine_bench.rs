//! Quick engine benchmark: `cargo run --release -p granum-dem --example engine_bench [N] [STEPS]`.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20000);
    let steps: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    for threads in [1, 2] {
        let mut sim = granum_dem::bench::engine_workload(n, threads, 3000);
        let r = granum_dem::bench::time_steps(&mut sim, steps);
        println!("{r:?}");
    }
}
