//! Synthetic study products and file checks shared by the integration tests.
#![allow(dead_code)]

use granum_plot::{LogFit, Map2d, MasterFit, Profile, StudyPoint, StudyReport};

/// A tiny deterministic pseudo-random sequence in [-1, 1] (no rand crate).
pub fn jitter(k: usize) -> f64 {
    let mut x = (k as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    x ^= x >> 29;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 32;
    (x % 20_001) as f64 / 10_000.0 - 1.0
}

/// The synthetic master curve used for the points.
pub fn master_fit() -> MasterFit {
    MasterFit {
        alpha: 0.03,
        beta: 0.45,
        zeta: 0.005,
        s0: 2.0,
        alpha_err: 0.004,
        beta_err: 0.06,
        zeta_err: 0.003,
        s0_err: 0.3,
        rms: 0.0021,
        n_points: 15,
        note: "all runs except campaign A".into(),
    }
}

pub fn log_fit() -> LogFit {
    LogFit {
        a: 0.035,
        b: 0.0135,
        s0: 2.0,
        a_err: 0.002,
        b_err: 0.0011,
        s0_err: 0.0,
        rms: 0.0023,
    }
}

/// Normalised strain rate of a widening band: a Gaussian in x around a
/// slowly drifting centre whose width grows with height; NaN above the bed.
pub fn strain_rate_map() -> Map2d {
    let x: Vec<f64> = (0..50).map(|i| -14.7 + 0.6 * i as f64).collect();
    let z: Vec<f64> = (0..45).map(|i| 0.3 + 0.6 * i as f64).collect();
    let mut values = Vec::with_capacity(x.len() * z.len());
    for &zz in &z {
        for &xx in &x {
            let w = 0.8 + 0.11 * zz;
            let c = 0.06 * zz;
            let v = if zz > 25.5 {
                f64::NAN
            } else {
                (-(xx - c).powi(2) / (2.0 * w * w)).exp()
            };
            values.push(v);
        }
    }
    Map2d {
        name: "A_0.5".into(),
        x,
        z,
        values,
        label: "normalised strain rate ĝ".into(),
        unit: "–".into(),
    }
}

pub fn profile(name: &str, amp: f64, width: f64, edges: (f64, f64)) -> Profile {
    let x: Vec<f64> = (0..50).map(|i| -14.7 + 0.6 * i as f64).collect();
    let y: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(i, &xx)| {
            amp * (-(xx * xx) / (2.0 * width * width)).exp() + 0.004 + 0.002 * jitter(i)
        })
        .collect();
    let yerr = Some(y.iter().map(|v| 0.08 * v + 0.001).collect());
    Profile {
        name: name.into(),
        x,
        y,
        yerr,
        band_edges: Some(edges),
    }
}

/// Campaigns A-F at values 0, 0.5, 1 (the quick preset) plus a finer A.
pub fn points() -> Vec<StudyPoint> {
    let fit = master_fit();
    let mut out = Vec::new();
    let mut k = 0;
    for c in ['A', 'B', 'C', 'D', 'E', 'F'] {
        let values: Vec<f64> = if c == 'A' {
            (0..=10).map(|i| i as f64 / 10.0).collect()
        } else {
            vec![0.0, 0.5, 1.0]
        };
        for v in values {
            k += 1;
            let (mu_s, mu_r, mu_t) = match c {
                'A' => (v, 0.0, 0.0),
                'B' => (0.5, v, 0.0),
                'C' => (0.5, 0.0, v),
                'D' => (0.5, v, 10.0),
                'E' => (0.5, 10.0, v),
                _ => (0.5, v, v),
            };
            let slope = match c {
                'A' => 1.5,
                'B' => 2.5,
                'C' => 0.8,
                'D' => 3.0,
                'E' => 1.2,
                _ => 3.4,
            };
            let base = if c == 'A' { 2.6 } else { 3.35 };
            let s = base + slope * v * (1.0 - 0.3 * v) + 0.1 * jitter(k);
            let m = fit.eval(s) + 0.002 * jitter(100 + k);
            out.push(StudyPoint {
                name: format!("{c}_{v}"),
                campaign: c,
                value: v,
                mu_s,
                mu_r,
                mu_t,
                s_over_d: s,
                s_err: 0.12 + 0.05 * jitter(200 + k).abs(),
                max_k2p: m,
                max_k2p_err: 0.0015 + 0.001 * jitter(300 + k).abs(),
                p: 11.0 + jitter(400 + k),
                steady_time: 400.0 + 50.0 * jitter(500 + k).abs(),
                wall_time: 120.0 + 10.0 * jitter(600 + k),
                alt: Default::default(),
            });
        }
    }
    out
}

pub fn synthetic_report() -> StudyReport {
    let mut r = StudyReport::new("granum study, preset quick (synthetic test data)");
    r.strain_rate_map = Some(strain_rate_map());
    r.analysis_window = Some((5.0, 20.0));
    r.profiles = vec![
        profile("A_0.5", 0.045, 2.0, (-2.4, 2.6)),
        profile("B_1", 0.075, 3.0, (-3.9, 4.1)),
        profile("C_1", 0.06, 2.4, (-2.9, 3.0)),
    ];
    r.points = points();
    r.master_fit = Some(master_fit());
    r.log_fit = Some(log_fit());
    r.settings = vec![
        ("preset".into(), "quick".into()),
        ("granum".into(), "0.1.0".into()),
        ("cell".into(), "W = 20 d, L = 8 d, bed 16 d".into()),
        ("kernel".into(), "Gaussian, w = 1 d".into()),
    ];
    r.steady_state = r
        .points
        .iter()
        .map(|p| {
            (
                p.name.clone(),
                format!(
                    "steady from t = {:.0}: wall force and S(t) block means within 2 s.e.",
                    p.steady_time
                ),
            )
        })
        .collect();
    r.notes = vec!["synthetic data for the test suite".into()];
    r.band_series = ["A_0.5", "B_1"]
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let t: Vec<f64> = (0..16).map(|b| 62.5 + 125.0 * b as f64).collect();
            granum_plot::BandSeries {
                name: name.to_string(),
                centre: (0..16).map(|b| 0.8 * jitter(700 + 20 * k + b)).collect(),
                width: (0..16)
                    .map(|b| 4.0 + k as f64 + 0.3 * jitter(800 + 20 * k + b))
                    .collect(),
                t,
                window_start: 500.0,
            }
        })
        .collect();
    // rows on their erf fits: the profile plus a small jitter
    r.erf_collapse = ["A_0.5", "B_1"]
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let u: Vec<f64> = (0..200).map(|i| -3.0 + 0.03 * i as f64).collect();
            let y = u
                .iter()
                .enumerate()
                .map(|(i, &u)| libm_erf(u) + 0.01 * jitter(900 + 200 * k + i))
                .collect();
            granum_plot::ErfCollapse {
                name: name.to_string(),
                rows: 4,
                u,
                y,
            }
        })
        .collect();
    r
}

/// erf by the rational approximation of Abramowitz & Stegun 7.1.26 (error below 1.5e-7).
fn libm_erf(u: f64) -> f64 {
    // Abramowitz & Stegun 7.1.26
    let t = 1.0 / (1.0 + 0.327_591_1 * u.abs());
    let p = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    (1.0 - p * (-u * u).exp()).copysign(u)
}

/// (width, height) from a PNG's IHDR chunk, or None if `bytes` is not a PNG.
pub fn png_size(bytes: &[u8]) -> Option<(u32, u32)> {
    const SIG: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
    if bytes.len() < 24 || bytes[..8] != SIG || &bytes[12..16] != b"IHDR" {
        return None;
    }
    let len = u32::from_be_bytes(bytes[8..12].try_into().ok()?);
    if len != 13 {
        return None;
    }
    let w = u32::from_be_bytes(bytes[16..20].try_into().ok()?);
    let h = u32::from_be_bytes(bytes[20..24].try_into().ok()?);
    Some((w, h))
}

/// Number of pixels of an RGB buffer that are not pure white.
pub fn non_white(rgb: &[u8]) -> usize {
    rgb.chunks_exact(3)
        .filter(|p| p != &[255, 255, 255])
        .count()
}

/// Number of pixels of exactly the colour `c`.
pub fn count_color(rgb: &[u8], c: [u8; 3]) -> usize {
    rgb.chunks_exact(3).filter(|p| *p == c).count()
}

/// Standard base64 decoder (to check the embedded figures round-trip).
pub fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => (c - b'A') as u32,
            b'a'..=b'z' => (c - b'a' + 26) as u32,
            b'0'..=b'9' => (c - b'0' + 52) as u32,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("bad base64 byte {c}"),
        }
    };
    let bytes = s.as_bytes();
    assert_eq!(bytes.len() % 4, 0, "base64 length");
    let mut out = Vec::new();
    for q in bytes.chunks(4) {
        let pad = q.iter().filter(|&&c| c == b'=').count();
        let n = q
            .iter()
            .map(|&c| if c == b'=' { 0 } else { val(c) })
            .fold(0u32, |acc, v| (acc << 6) | v);
        let b = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&b[..3 - pad]);
    }
    out
}
