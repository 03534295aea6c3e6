//! `granum bench`: speed measurements (never part of the test suite).

use anyhow::Result;
use clap::Subcommand;

#[derive(Subcommand)]
pub enum BenchCmd {
    /// Engine benchmark: a settled polydisperse packing on a fixed bottom layer,
    /// periodic in x and y, full four-spring law, sheared slowly.
    Engine {
        /// Thread counts to measure (comma separated).
        #[arg(long, value_delimiter = ',', default_value = "1,2")]
        threads: Vec<usize>,
        /// Number of free particles.
        #[arg(long, default_value_t = 20000)]
        particles: usize,
        /// Timed steps per thread count.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Untimed settling steps before timing.
        #[arg(long, default_value_t = 4000)]
        settle: u64,
    },
}

pub fn bench(cmd: BenchCmd) -> Result<()> {
    match cmd {
        BenchCmd::Engine {
            threads,
            particles,
            steps,
            settle,
        } => {
            println!("engine benchmark: {particles} free particles, {steps} timed steps");
            let mut base = None;
            for t in threads {
                let mut sim = granum_dem::bench::engine_workload(particles, t, settle);
                let r = granum_dem::bench::time_steps(&mut sim, steps);
                let ratio = base.map(|b: f64| r.particle_steps_per_s / b);
                base.get_or_insert(r.particle_steps_per_s);
                println!(
                    "threads {:>2}: {:.3e} particle-steps/s ({} particles, {:.2} s, {:.2} contacts per free particle, {} list builds){}",
                    r.threads,
                    r.particle_steps_per_s,
                    r.particles,
                    r.seconds,
                    r.contacts_per_particle,
                    r.neighbor_builds,
                    ratio.map(|x| format!(", x{x:.2} vs first")).unwrap_or_default()
                );
            }
            Ok(())
        }
    }
}
