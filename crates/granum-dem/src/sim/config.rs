//! Run-time settings of a simulation ([`SimConfig`]) and the choice of pair
//! kernel that follows from them and from the species table.

use crate::domain::Domain;
use crate::species::SpeciesTable;
use glam::DVec3;

/// Run-time settings of the engine.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// Time step Δt.
    pub dt: f64,
    /// Gravitational acceleration, applied to free particles.
    pub gravity: DVec3,
    /// The simulation box and its periodic axes.
    pub domain: Domain,
    /// Verlet skin (absolute length). Results do not depend on it (the list
    /// is complete either way); it trades list size (memory, distance tests)
    /// against rebuilds. Default 0.1 (about 0.1 d in the study's units).
    pub skin: f64,
    /// Worker threads (1 = serial).
    pub threads: usize,
    /// Re-sort particles in cell order at each neighbour-list rebuild.
    pub spatial_sort: bool,
    /// Refuse a dt above t_c/5 unless this is set.
    pub allow_unstable_dt: bool,
    /// Stop when an overlap between two free particles exceeds this fraction
    /// of the smaller radius.
    pub max_overlap_fraction: f64,
    /// The same for contacts with fixed particles and walls. A free particle
    /// caught by prescribed wall motion can be squeezed deeply without any
    /// numerical blow-up, so this limit is usually looser.
    pub max_overlap_fraction_fixed: f64,
    /// Evaluate touching particle pairs several at a time in SIMD lanes
    /// ([`crate::law`]'s lane kernel, used when all species pairs share one
    /// parameter set). Bit-identical to the one-pair-at-a-time kernel; off is
    /// for testing that.
    pub simd: bool,
    /// With `simd`: use the 8-lane AVX-512 kernel where the CPU has AVX-512F
    /// (else the 4-lane AVX2 kernel). Bit-identical either way. On by
    /// default: on the AMD EPYC (AVX-512F) we measure on, 8 lanes run at
    /// 1.05-1.28 of the speed of 4 on the reference cell and 1.10 on two
    /// threads of a paper shear state (docs/performance-log.md, row 35).
    pub avx512: bool,
}

impl SimConfig {
    /// Settings for time step `dt` in `domain`, everything else at its default:
    /// no gravity, skin 0.1, one thread, spatial sorting and SIMD lanes on
    /// (8 lanes where the CPU has AVX-512F),
    /// a step above t_c/5 refused, both overlap limits 0.5.
    pub fn new(dt: f64, domain: Domain) -> Self {
        Self {
            dt,
            gravity: DVec3::ZERO,
            domain,
            skin: 0.1,
            threads: 1,
            spatial_sort: true,
            allow_unstable_dt: false,
            max_overlap_fraction: 0.5,
            max_overlap_fraction_fixed: 0.5,
            simd: true,
            avx512: true,
        }
    }
}

/// The pair kernel a simulation dispatches to (all give the same bits).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KernelKind {
    /// One pair at a time (the scalar contact law).
    Scalar,
    /// The lane kernel (several pairs per step of the law) with portable lanes
    /// (targets other than x86_64).
    #[cfg(not(target_arch = "x86_64"))]
    Lanes,
    /// The lane kernel compiled with AVX2 (4 f64 per register).
    #[cfg(target_arch = "x86_64")]
    LanesAvx2,
    /// The lane kernel compiled with AVX-512F (8 f64 per register).
    #[cfg(target_arch = "x86_64")]
    LanesAvx512,
}

impl KernelKind {
    /// The widest lane kernel this CPU runs, AVX-512 only if `avx512` (the
    /// scalar kernel on x86_64 without AVX2).
    pub(super) fn best_lanes(avx512: bool) -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if avx512 && std::arch::is_x86_feature_detected!("avx512f") {
                KernelKind::LanesAvx512
            } else if std::arch::is_x86_feature_detected!("avx2") {
                KernelKind::LanesAvx2
            } else {
                KernelKind::Scalar
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = avx512;
            KernelKind::Lanes
        }
    }

    /// A short name for reports: `scalar`, `lanes`, `avx2`, `avx512`.
    pub fn name(self) -> &'static str {
        match self {
            KernelKind::Scalar => "scalar",
            #[cfg(not(target_arch = "x86_64"))]
            KernelKind::Lanes => "lanes",
            #[cfg(target_arch = "x86_64")]
            KernelKind::LanesAvx2 => "avx2",
            #[cfg(target_arch = "x86_64")]
            KernelKind::LanesAvx512 => "avx512",
        }
    }
}

/// The parameters of every species pair when they are all equal.
pub(super) fn uniform_params(species: &SpeciesTable) -> Option<crate::species::ContactParams> {
    let n = species.len() as u16;
    if n == 0 {
        return None;
    }
    let first = *species.get(0, 0);
    (0..n)
        .all(|a| (0..n).all(|b| *species.get(a, b) == first))
        .then_some(first)
}
