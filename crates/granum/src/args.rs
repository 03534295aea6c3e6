//! The command line: one argument struct per subcommand, closed choices as value
//! enums, parsed by clap into the library's types.

use clap::{Args, Parser, Subcommand, ValueEnum};
use granum_campaign::{Campaign, NamedPoint};
use granum_run::cell::Stage;
use granum_run::reference::{BenchModel, KernelChoice};
use granum_study::sizing::Limit;
use std::path::PathBuf;
use std::str::FromStr;

/// `granum`.
#[derive(Parser)]
#[command(
    name = "granum",
    version,
    about = "Granular micromechanics: DEM shear cell, coarse graining, parameter study"
)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub cmd: Cmd,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Cmd {
    /// Run (or continue) a split-bottom shear cell: walls, fill, shear.
    Run(RunArgs),
    /// Print a built-in scenario as a commented TOML file.
    Preset(PresetArgs),
    /// Coarse-grain a run's stored samples again (other width, grid or window).
    Cg(CgArgs),
    /// Analyse a finished run again: steady state, shear band, skew stress -> metrics.json.
    Analyze(AnalyzeArgs),
    /// Run the parameter study (campaigns A-F) and draw its figures and report.
    Study(StudyArgs),
    /// Run one point of a study directory (what the schedulers call).
    RunPoint(RunPointArgs),
    /// Convert LAMMPS data files and granum checkpoints (.data, .bin -> .data, .vtu).
    Convert(ConvertArgs),
    /// Benchmarks.
    Bench {
        /// Which benchmark.
        #[command(subcommand)]
        what: BenchCmd,
    },
}

/// A built-in preset (cell and study).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PresetName {
    /// CI and a first look.
    Smoke,
    /// Laptop reproduction of the paper's skew-peak orderings.
    Quick,
    /// The study as published.
    Paper,
}

impl PresetName {
    /// The study preset.
    pub fn study(self) -> granum_campaign::Preset {
        use granum_campaign::Preset;
        match self {
            PresetName::Smoke => Preset::Smoke,
            PresetName::Quick => Preset::Quick,
            PresetName::Paper => Preset::Paper,
        }
    }

    /// The cell preset.
    pub fn cell(self) -> granum_io::scenario::Preset {
        self.study().cell()
    }
}

/// A stage a run can stop after.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StopStage {
    /// After the rough walls are made.
    Walls,
    /// After the fill has settled.
    Fill,
}

impl StopStage {
    /// The cell stage.
    pub fn stage(self) -> Stage {
        match self {
            StopStage::Walls => Stage::Walls,
            StopStage::Fill => Stage::Fill,
        }
    }
}

/// Where the study's points run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SchedulerKind {
    /// On this machine, several points side by side.
    Local,
    /// As a SLURM job array (and a collect job).
    Slurm,
}

/// A campaign letter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CampaignLetter {
    /// Campaign A.
    #[value(name = "A")]
    A,
    /// Campaign B.
    #[value(name = "B")]
    B,
    /// Campaign C.
    #[value(name = "C")]
    C,
    /// Campaign D.
    #[value(name = "D")]
    D,
    /// Campaign E.
    #[value(name = "E")]
    E,
    /// Campaign F.
    #[value(name = "F")]
    F,
}

impl CampaignLetter {
    /// The campaign.
    pub fn campaign(self) -> Campaign {
        match self {
            CampaignLetter::A => Campaign::A,
            CampaignLetter::B => Campaign::B,
            CampaignLetter::C => Campaign::C,
            CampaignLetter::D => Campaign::D,
            CampaignLetter::E => Campaign::E,
            CampaignLetter::F => Campaign::F,
        }
    }
}

/// The contact model of the reference case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelName {
    /// Sliding, rolling and torsion.
    Full,
    /// Sliding only.
    #[value(alias = "slide")]
    Sliding,
}

impl ModelName {
    /// The benchmark model.
    pub fn model(self) -> BenchModel {
        match self {
            ModelName::Full => BenchModel::Full,
            ModelName::Sliding => BenchModel::Sliding,
        }
    }
}

/// A pair kernel a benchmark may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum KernelName {
    /// 4 lanes (AVX2).
    #[value(alias = "avx2")]
    Lanes,
    /// What runs use: 8 lanes (AVX-512) where the CPU has them, else 4.
    Avx512,
    /// One pair at a time.
    Scalar,
}

impl KernelName {
    /// The benchmark's kernel choice.
    pub fn choice(self) -> KernelChoice {
        match self {
            KernelName::Lanes => KernelChoice::Lanes,
            KernelName::Avx512 => KernelChoice::Avx512,
            KernelName::Scalar => KernelChoice::Scalar,
        }
    }
}

/// Three friction coefficients `mu_s,mu_r,mu_t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mu(pub [f64; 3]);

impl FromStr for Mu {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let v: Vec<f64> = s
            .split(',')
            .map(|x| {
                x.trim()
                    .parse::<f64>()
                    .map_err(|e| format!("`{}`: {e}", x.trim()))
            })
            .collect::<Result<_, _>>()?;
        match v[..] {
            [a, b, c] => Ok(Mu([a, b, c])),
            _ => Err(format!(
                "needs three values mu_s,mu_r,mu_t, got {}",
                v.len()
            )),
        }
    }
}

fn named_point(s: &str) -> Result<NamedPoint, granum_campaign::CampaignError> {
    NamedPoint::parse(s.trim())
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) => Err(format!("{v}: expected a positive number")),
        Err(e) => Err(e.to_string()),
    }
}

fn at_least_one(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(v) => Ok(v),
        Err(e) => Err(e.to_string()),
    }
}

/// `granum run`.
#[derive(Args)]
pub struct RunArgs {
    /// Scenario file (TOML). Omit it to use --preset.
    pub scenario: Option<PathBuf>,
    /// Built-in scenario.
    #[arg(long, value_enum, conflicts_with = "scenario")]
    pub preset: Option<PresetName>,
    /// Run directory (created if missing; an unfinished run there is continued).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue the run in this directory from its last checkpoint.
    #[arg(long, conflicts_with_all = ["scenario", "preset", "out"])]
    pub resume: Option<PathBuf>,
    /// Worker threads.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Friction coefficients overriding the scenario's (mu_s,mu_r,mu_t).
    #[arg(long, value_name = "MU_S,MU_R,MU_T")]
    pub mu: Option<Mu>,
    /// Stop after this stage, keeping its state file (the shear stage ends the run anyway).
    #[arg(long, value_enum)]
    pub until: Option<StopStage>,
    /// Start from another run's stage file (stage_walls.bin / stage_fill.bin).
    #[arg(long, conflicts_with = "resume")]
    pub from: Option<PathBuf>,
    /// End every stage after this many of its steps, the pours as if
    /// settled (checks and benchmarks of large cells: not a physical run).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub stage_steps: Option<u64>,
}

/// `granum preset`.
#[derive(Args)]
pub struct PresetArgs {
    /// The preset.
    #[arg(value_enum)]
    pub name: PresetName,
}

/// `granum cg`.
#[derive(Args)]
pub struct CgArgs {
    /// Run directory (with samples.bin). Omit it to coarse-grain another
    /// code's output (--lammps, --mercury or --plain).
    #[arg(required_unless_present_any = ["lammps", "mercury", "plain"])]
    pub dir: Option<PathBuf>,
    /// LAMMPS/LIGGGHTS input: the custom atom dump and, optionally, the
    /// local dump of the contacts (frames matched on the timestep).
    #[arg(long, num_args = 1..=2, value_names = ["ATOMS", "CONTACTS"],
          conflicts_with_all = ["dir", "mercury", "plain"])]
    pub lammps: Option<Vec<PathBuf>>,
    /// MercuryDPM input: the .data file and, optionally, the .fstat file.
    #[arg(long, num_args = 1..=2, value_names = ["DATA", "FSTAT"],
          conflicts_with_all = ["dir", "lammps", "plain"])]
    pub mercury: Option<Vec<PathBuf>>,
    /// Plain-format input: a directory of particles_N.csv / contacts_N.csv.
    #[arg(long, conflicts_with_all = ["dir", "lammps", "mercury"])]
    pub plain: Option<PathBuf>,
    /// Mapping file (TOML) for another code's output: columns, fixed types,
    /// density, time per timestep (see docs/formats.md).
    #[arg(long)]
    pub mapping: Option<PathBuf>,
    /// Grid region for another code's output: x0 x1 z0 z1 (default: the box).
    #[arg(long, num_args = 4, value_names = ["X0", "X1", "Z0", "Z1"], allow_negative_numbers = true)]
    pub region: Option<Vec<f64>>,
    /// Kernel width w (standard deviation); the cutoff stays the scenario's
    /// multiple of w (3 w for another code's output).
    #[arg(long, value_parser = positive)]
    pub width: Option<f64>,
    /// Grid points in x and z.
    #[arg(long, num_args = 2, value_names = ["NX", "NZ"], value_parser = at_least_one)]
    pub grid: Option<Vec<usize>>,
    /// Averaging window in shear time (another code's output: in its time).
    #[arg(long, num_args = 2, value_names = ["T0", "T1"], allow_negative_numbers = true)]
    pub window: Option<Vec<f64>>,
    /// Blocks for the error bars.
    #[arg(long, value_parser = at_least_one)]
    pub blocks: Option<usize>,
    /// Output directory (default: a subdirectory of the run named by the
    /// settings; required for another code's output).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `granum analyze`.
#[derive(Args)]
pub struct AnalyzeArgs {
    /// Run directory.
    pub dir: PathBuf,
}

/// `granum study`.
#[derive(Args)]
pub struct StudyArgs {
    /// The study's preset.
    #[arg(long, value_enum, default_value_t = PresetName::Smoke)]
    pub preset: PresetName,
    /// Study directory (default: study-PRESET).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Points run in parallel (local scheduler; default: chosen from the
    /// cell size and the cores, printed at start).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Threads per point (default: chosen with --jobs).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Print the plan (every named point, the shared ones, the distinct count) and stop.
    #[arg(long)]
    pub dry_run: bool,
    /// Only build the table, fit and report from the points that have finished.
    #[arg(long)]
    pub collect: bool,
    /// Run only these named points (comma-separated, e.g. A_0,B_1); shared
    /// points count for every name they stand for.
    #[arg(long, value_delimiter = ',', value_parser = named_point)]
    pub points: Vec<NamedPoint>,
    /// Run only these campaigns (comma-separated letters, e.g. B,C).
    #[arg(long, value_delimiter = ',', value_enum, ignore_case = true)]
    pub campaigns: Vec<CampaignLetter>,
    /// Run every point this many times with independent seeds (fresh walls
    /// and fill); the table gives the mean and the replica spread.
    #[arg(long, default_value_t = 1)]
    pub replicas: u32,
    /// Start every point's shear from one prepared bed (per replica), so
    /// that differences between points are not packing noise.
    #[arg(long)]
    pub shared_bed: bool,
    /// Where the points run.
    #[arg(long, value_enum, default_value_t = SchedulerKind::Local)]
    pub scheduler: SchedulerKind,
    /// Print every point's state (done, running, queued, failed, not started) of the
    /// study in DIR, with elapsed and remaining time; exit code 0 only when all are done.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "dry_run", "collect"])]
    pub status: Option<PathBuf>,
    /// With --status: JSON instead of text.
    #[arg(long, requires = "status")]
    pub json: bool,
    /// SLURM time limit per task (`auto`: from the scenario's particle-steps and
    /// the engine speed, with margin).
    #[arg(long, default_value = "auto")]
    pub slurm_time: Limit,
    /// Engine speed for `--slurm-time auto`, particle-steps/s per task (default:
    /// measured here with the `granum bench engine` workload).
    #[arg(long)]
    pub slurm_speed: Option<f64>,
    /// SLURM partition.
    #[arg(long)]
    pub slurm_partition: Option<String>,
    /// SLURM account.
    #[arg(long)]
    pub slurm_account: Option<String>,
    /// SLURM memory per task (`auto`: from particles, contacts and the CG grid, with margin).
    #[arg(long, default_value = "auto")]
    pub slurm_mem: Limit,
    /// MPI ranks per point (SLURM: each point an N-task job started by
    /// `srun`; needs granum built with `--features mpi`). The results do not
    /// depend on it.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub ranks: u32,
    /// `srun --mpi=` plugin for points on several ranks (`pmix` for Open MPI).
    #[arg(long, default_value = "pmix")]
    pub slurm_mpi: String,
}

/// `granum run-point`.
#[derive(Args)]
pub struct RunPointArgs {
    /// Point directory (with params.json).
    pub dir: PathBuf,
    /// The study's preset.
    #[arg(long, value_enum)]
    pub preset: PresetName,
    /// Worker threads.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
}

/// `granum convert`.
#[derive(Args)]
pub struct ConvertArgs {
    /// LAMMPS data file (.data, .lmp) or granum checkpoint (checkpoint.bin, stage_*.bin).
    pub input: PathBuf,
    /// Output: .data (LAMMPS) or .vtu (ParaView).
    pub output: PathBuf,
}

/// `granum bench`.
#[derive(Subcommand)]
pub enum BenchCmd {
    /// Engine benchmark: a settled polydisperse packing on a fixed bottom layer,
    /// periodic in x and y, full four-spring law, sheared slowly.
    Engine(EngineBenchArgs),
    /// Cost of on-the-fly coarse graining at the study's cadence (one sample
    /// every `--every` steps) relative to the simulation, on the reference state.
    Cg(CgBenchArgs),
    /// A real study point, stage by stage, through the code path of `run`
    /// (CG, time series, checkpoints at the preset's cadence), with the
    /// projected wall time of a full point and of the study.
    Point(PointBenchArgs),
    /// The reference case of bench/lammps/README.md, read from a LAMMPS data file.
    Cell(CellBenchArgs),
    /// Coarse graining from each input source on the same frames of the
    /// reference case: granum's own samples, a LAMMPS dump, MercuryDPM files
    /// and plain CSV, with frames/s and the largest difference to granum's own
    /// fields.
    Ingest(IngestBenchArgs),
    /// One cell on the ranks of an MPI launch (or on this process): the
    /// shear state of a run's stage file or the reference case stepped by
    /// the engine, with the decomposition's counts (particles, ghosts and
    /// bytes per rank) and the state digest, which must not depend on the
    /// number of ranks or threads. `bench/ranks-vs-threads.sh` alternates
    /// ranks and threads on the same state.
    Ranks(RanksBenchArgs),
    /// The decomposition of a state over 2-64 ranks, counted (not timed):
    /// particles and ghosts per rank, bytes each sends per step, engine and
    /// whole-cell-view memory per rank, from the code that runs it.
    Decomposition(DecompositionBenchArgs),
}

/// `granum bench decomposition`.
#[derive(Args)]
pub struct DecompositionBenchArgs {
    /// LAMMPS write_data file of the reference case.
    #[arg(long, required_unless_present = "from", conflicts_with = "from")]
    pub lammps_data: Option<PathBuf>,
    /// A run's saved state (a stage file or checkpoint).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Rank counts (comma separated).
    #[arg(long, value_delimiter = ',', default_value = "2,4,8,16,32,64")]
    pub ranks: Vec<usize>,
}

/// `granum bench ranks`.
#[derive(Args)]
pub struct RanksBenchArgs {
    /// LAMMPS write_data file of the reference case.
    #[arg(long, required_unless_present = "from", conflicts_with = "from")]
    pub lammps_data: Option<PathBuf>,
    /// A run's saved state (stage_fill.bin: the shear stage of a settled bed).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Timed steps.
    #[arg(long, default_value_t = 2020)]
    pub steps: u64,
    /// Steps per engine call (a run calls it per 101 steps, at the stage
    /// tests).
    #[arg(long, default_value_t = 101, value_parser = clap::value_parser!(u64).range(1..))]
    pub chunk: u64,
    /// Every this many steps, what a run does for a time-series row: gather
    /// the particles and the contacts' diagnostics terms on every rank, and
    /// sum the diagnostics (one process too) (202 = 2 x 101: about one row
    /// per time unit of the study's presets); a multiple of --chunk is used.
    #[arg(long, default_value_t = 202, value_parser = clap::value_parser!(u64).range(1..))]
    pub sync_every: u64,
    /// Threads per rank.
    #[arg(long, default_value_t = 1, value_parser = at_least_one)]
    pub threads: usize,
    /// How the slabs are balanced: `count` (by particle count, as a run
    /// does) or `time` (by count, then again by the ranks' measured speed
    /// at list rebuilds, at least 500 steps apart, when the slowest rank
    /// took 5 % more than the mean).
    #[arg(long, value_enum, default_value_t = BalanceArg::Count)]
    pub balance: BalanceArg,
}

/// How `granum bench ranks` balances the slabs.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BalanceArg {
    /// By particle count only.
    Count,
    /// By particle count, then by the ranks' measured speed.
    Time,
}

/// `granum bench engine`.
#[derive(Args)]
pub struct EngineBenchArgs {
    /// Thread counts to measure (comma separated).
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// Number of free particles.
    #[arg(long, default_value_t = 20000)]
    pub particles: usize,
    /// Timed steps per thread count.
    #[arg(long, default_value_t = 2000)]
    pub steps: u64,
    /// Untimed settling steps before timing.
    #[arg(long, default_value_t = 4000)]
    pub settle: u64,
}

/// `granum bench cg`.
#[derive(Args)]
pub struct CgBenchArgs {
    /// LAMMPS write_data file of the reference state.
    #[arg(long)]
    pub lammps_data: PathBuf,
    /// Steps between samples (the paper: 10 time units = 2011 steps).
    #[arg(long, default_value_t = 2011)]
    pub every: u64,
    /// Samples to time.
    #[arg(long, default_value_t = 3)]
    pub samples: u64,
    /// Worker threads.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
}

/// `granum bench point`.
#[derive(Args)]
pub struct PointBenchArgs {
    /// The preset of the point.
    #[arg(long, value_enum, default_value_t = PresetName::Paper)]
    pub preset: PresetName,
    /// Steps timed per stage (each stage ends after them; the paper
    /// preset takes a CG sample every 2011 steps).
    #[arg(long, default_value_t = 2100, value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: u64,
    /// Threads per point.
    #[arg(long, default_value_t = 1, value_parser = at_least_one)]
    pub threads: usize,
    /// Points run side by side (as `study --jobs`).
    #[arg(long, default_value_t = 1, value_parser = at_least_one)]
    pub jobs: usize,
    /// Friction mu_s,mu_r,mu_t.
    #[arg(long, value_name = "MU_S,MU_R,MU_T", default_value = "0.5,0,0")]
    pub mu: Mu,
    /// Start from a stage file of a real run (e.g. DIR/stage_fill.bin:
    /// time the shear stage of a settled bed).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Verlet skin (default: the cell's).
    #[arg(long)]
    pub skin: Option<f64>,
}

/// `granum bench ingest`.
#[derive(Args)]
pub struct IngestBenchArgs {
    /// LAMMPS write_data file (atom style sphere; type 2 = fixed wall).
    #[arg(long)]
    pub lammps_data: PathBuf,
    /// Frames written and read back.
    #[arg(long, default_value_t = 8)]
    pub frames: usize,
    /// Steps between frames.
    #[arg(long, default_value_t = 50)]
    pub every: u64,
    /// Steps before the first frame.
    #[arg(long, default_value_t = 200)]
    pub warmup: u64,
    /// Kernel width w.
    #[arg(long, default_value_t = 1.0)]
    pub width: f64,
    /// Where the frames are written (kept); default a temporary directory.
    #[arg(long)]
    pub dir: Option<PathBuf>,
}

/// `granum bench cell`.
#[derive(Args)]
pub struct CellBenchArgs {
    /// LAMMPS write_data file (atom style sphere; type 2 = fixed wall).
    #[arg(long, required_unless_present = "from", conflicts_with = "from")]
    pub lammps_data: Option<PathBuf>,
    /// Instead of the reference case: a run's saved state (checkpoint.bin,
    /// checkpoint.prev.bin, stage_fill.bin), stepped by the engine alone
    /// exactly as `run` restores it (the state's own scenario: dt, skins,
    /// flat walls, friction, wall velocities), with no CG, time series or
    /// checkpoints; `bench point --from` the same file times it through
    /// the run loop.
    #[arg(long, conflicts_with_all = ["model", "no_sort"])]
    pub from: Option<PathBuf>,
    /// With --from: this Verlet skin instead of the state's (results do not
    /// depend on it, bit for bit; only the speed does).
    #[arg(long, requires = "from")]
    pub skin: Option<f64>,
    /// Timed steps.
    #[arg(long, default_value_t = 10000)]
    pub steps: u64,
    /// Thread counts to measure (comma separated).
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// Contact model.
    #[arg(long, value_enum, default_value_t = ModelName::Full)]
    pub model: ModelName,
    /// Untimed steps before timing.
    #[arg(long, default_value_t = 0)]
    pub warmup: u64,
    /// Turn spatial sorting off.
    #[arg(long)]
    pub no_sort: bool,
    /// Pair kernels to measure (comma separated; each with every thread count,
    /// interleaved so that all see the same machine load).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "avx512")]
    pub kernels: Vec<KernelName>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn closed_choices_parse_and_others_are_refused() {
        let cli = Cli::try_parse_from([
            "granum",
            "study",
            "--preset",
            "quick",
            "--campaigns",
            "b,C",
            "--points",
            "A_0.5, B_1",
            "--scheduler",
            "slurm",
            "--slurm-mem",
            "4G",
        ])
        .unwrap();
        let Cmd::Study(a) = cli.cmd else {
            panic!("not study")
        };
        assert_eq!(a.preset, PresetName::Quick);
        assert_eq!(a.campaigns, [CampaignLetter::B, CampaignLetter::C]);
        assert_eq!(a.points.len(), 2);
        assert_eq!(a.scheduler, SchedulerKind::Slurm);
        assert_eq!(a.slurm_time, Limit::Auto);
        assert_eq!(a.slurm_mem, Limit::Given("4G".into()));
        for bad in [
            &["granum", "study", "--preset", "huge"][..],
            &["granum", "study", "--campaigns", "G"],
            &["granum", "study", "--scheduler", "pbs"],
            &["granum", "run", "--preset", "smoke", "--until", "shear"],
            &["granum", "run", "--preset", "smoke", "--mu", "0.5,0"],
            &[
                "granum",
                "bench",
                "cell",
                "--lammps-data",
                "x",
                "--model",
                "hertz",
            ],
            &["granum", "bench", "point", "--jobs", "0"],
        ] {
            assert!(Cli::try_parse_from(bad).is_err(), "{bad:?} parsed");
        }
        let e = Cli::try_parse_from(["granum", "study", "--points", "X_1"])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("`X_1` is not a run name like `A_0.5`"), "{e}");
        let e = Cli::try_parse_from(["granum", "run", "--mu", "1,2"])
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("needs three values mu_s,mu_r,mu_t, got 2"),
            "{e}"
        );
        let cli = Cli::try_parse_from([
            "granum",
            "bench",
            "cell",
            "--lammps-data",
            "x",
            "--model",
            "slide",
        ])
        .unwrap();
        let Cmd::Bench {
            what: BenchCmd::Cell(c),
        } = cli.cmd
        else {
            panic!("not bench cell")
        };
        assert_eq!(c.model, ModelName::Sliding);
        let cli = Cli::try_parse_from([
            "granum",
            "run",
            "--preset",
            "paper",
            "--until",
            "fill",
            "--mu",
            "0.5,0.1,0",
        ])
        .unwrap();
        let Cmd::Run(r) = cli.cmd else {
            panic!("not run")
        };
        assert_eq!(r.until, Some(StopStage::Fill));
        assert_eq!(r.mu, Some(Mu([0.5, 0.1, 0.0])));
    }
}
