//! The reference case of the speed comparison (bench/lammps/README.md): a settled
//! split-bottom cell read from a LAMMPS `write_data` file (atom style sphere;
//! type 1 free, type 2 fixed wall moving with ±v_y by the sign of x), run
//! with the study's parameters and the file's box (periodic in y; x and z
//! open, as LAMMPS's `boundary f p f` without walls).

use granum_dem::{
    ContactParams, DVec3, DemError, Domain, Kind, Particles, SimConfig, Simulation, SpeciesTable,
};
use granum_io::lammps::LammpsData;

/// Which contact law the benchmark runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BenchModel {
    /// Sliding, rolling and torsion, all μ = 0.5.
    Full,
    /// Sliding only, μ_s = 0.5.
    Sliding,
}

/// Converts LAMMPS atoms into granum particles: granum id = LAMMPS id − 1
/// (so the order of ids, hence who is P, is kept); velocities of free atoms
/// are taken from the file when it has them; fixed atoms get ±`wall_velocity`
/// in y by the sign of x.
pub fn particles_from_lammps(data: &LammpsData, wall_velocity: f64) -> Particles {
    let mut order: Vec<usize> = (0..data.atoms.len()).collect();
    order.sort_by_key(|&k| data.atoms[k].id);
    let vels = data.velocities_in_atom_order();
    let mut p = Particles::new();
    for &k in &order {
        let a = &data.atoms[k];
        let r = 0.5 * a.diameter;
        let mass = a.density * std::f64::consts::PI / 6.0 * a.diameter.powi(3);
        let kind = if a.atom_type == 2 {
            Kind::Fixed
        } else {
            Kind::Free
        };
        let pos = DVec3::from_array(a.position);
        let idx = p.add_with_mass(pos, r, mass, 0, kind);
        p.id[idx] = (a.id as u32).saturating_sub(1);
        if let (Some(v), Kind::Free) = (&vels, kind) {
            p.vel[idx] = DVec3::from_array(v[k].0);
            p.omega[idx] = DVec3::from_array(v[k].1);
        }
        if kind == Kind::Fixed {
            let s = if pos.x > 0.0 {
                wall_velocity
            } else {
                -wall_velocity
            };
            p.vel[idx] = DVec3::new(0.0, s, 0.0);
        }
    }
    p
}

/// Which pair kernel a benchmark may use (all give the same bits).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KernelChoice {
    /// 4 lanes (AVX2 on x86_64).
    Lanes,
    /// The engine's default: 8 lanes (AVX-512) where the CPU has them, else
    /// as `Lanes`.
    Avx512,
    /// The one-pair-at-a-time kernel.
    Scalar,
}

impl KernelChoice {
    /// Sets the engine switches that select this kernel.
    pub fn apply(self, cfg: &mut SimConfig) {
        cfg.simd = self != KernelChoice::Scalar;
        cfg.avx512 = self == KernelChoice::Avx512;
    }
}

/// The reference simulation: dt = 0.001, g = 1, k_n = 2000, all γ = 2.5.
pub fn reference_simulation(
    data: &LammpsData,
    model: BenchModel,
    threads: usize,
    spatial_sort: bool,
    kernel: KernelChoice,
) -> Result<Simulation, DemError> {
    let p = particles_from_lammps(data, 0.0125);
    let b = data.bounds;
    let periodic = [false, true, false];
    let domain = Domain::new(
        DVec3::new(b[0][0], b[1][0], b[2][0]),
        DVec3::new(b[0][1], b[1][1], b[2][1]),
        periodic,
    );
    let (mu_r, mu_t) = match model {
        BenchModel::Full => (0.5, 0.5),
        BenchModel::Sliding => (0.0, 0.0),
    };
    let params = ContactParams::study(2000.0, 2.5, 0.5, mu_r, mu_t);
    let mut cfg = SimConfig::new(0.001, domain);
    cfg.gravity = DVec3::new(0.0, 0.0, -1.0);
    cfg.threads = threads;
    cfg.spatial_sort = spatial_sort;
    cfg.max_overlap_fraction_fixed = 1.0;
    kernel.apply(&mut cfg);
    Simulation::new(cfg, p, SpeciesTable::uniform(1, params), vec![])
}

/// Writes particles as a LAMMPS data file description (atom style sphere;
/// free particles type 1, fixed type 2; velocities included).
pub fn lammps_from_particles(p: &Particles, bounds: [[f64; 2]; 3], title: &str) -> LammpsData {
    use granum_io::lammps::{Atom, Velocity};
    let mut atoms = Vec::with_capacity(p.len());
    let mut vels = Vec::with_capacity(p.len());
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by_key(|&k| p.id[k]);
    for &k in &order {
        let d = 2.0 * p.radius[k];
        let volume = std::f64::consts::PI / 6.0 * d * d * d;
        let id = p.id[k] as u64 + 1;
        atoms.push(Atom {
            id,
            atom_type: if p.kind[k] == Kind::Fixed { 2 } else { 1 },
            diameter: d,
            density: p.mass[k] / volume,
            position: p.pos[k].to_array(),
            image: None,
        });
        vels.push(Velocity {
            id,
            velocity: p.vel[k].to_array(),
            angular_velocity: p.omega[k].to_array(),
        });
    }
    LammpsData {
        title: title.to_string(),
        atom_types: 2,
        bounds,
        tilt: None,
        atoms,
        velocities: Some(vels),
        ignored_sections: Vec::new(),
    }
}
