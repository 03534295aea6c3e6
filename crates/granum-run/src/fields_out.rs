//! Writes the time-averaged fields of a run: `fields.npz` (every field and its
//! standard error with the grid coordinates and metadata), `fields.vti`
//! (ParaView image data) and `profiles.csv` (z-averaged profiles across x).

use crate::rundir::RunDir;
use granum_cg::{Fields, FieldsMeta};
use serde::Serialize;
use std::path::Path;

/// The metadata of a set of fields as written into `fields.npz` (entry
/// `metadata.json`) and handed to Python.
#[derive(Serialize)]
struct MetaJson<'a> {
    kernel: &'a str,
    width: f64,
    cutoff: f64,
    coordinates: &'a str,
    window: [f64; 2],
    n_samples: u64,
    n_blocks: usize,
    n_blocks_used: usize,
    block_samples: &'a [u64],
    first_sample_time: f64,
    last_sample_time: f64,
    divisor: f64,
    domain_lo: [f64; 3],
    domain_hi: [f64; 3],
    units: &'static str,
    granum_version: &'static str,
    #[serde(flatten)]
    extra: serde_json::Map<String, serde_json::Value>,
}

/// The fields' metadata as a JSON object, with granum's version and the
/// `extra` entries (e.g. the scenario name or the input files); non-finite
/// numbers are written as null.
pub fn meta_json(meta: &FieldsMeta, extra: &[(&str, serde_json::Value)]) -> String {
    let m = MetaJson {
        kernel: &meta.kernel,
        width: meta.width,
        cutoff: meta.cutoff,
        coordinates: &meta.coordinates,
        window: meta.window,
        n_samples: meta.n_samples,
        n_blocks: meta.n_blocks,
        n_blocks_used: meta.n_blocks_used,
        block_samples: &meta.block_samples,
        first_sample_time: meta.first_sample_time,
        last_sample_time: meta.last_sample_time,
        divisor: meta.divisor,
        domain_lo: meta.domain.lo,
        domain_hi: meta.domain.hi,
        units: "length d, mass m, time sqrt(d/g)",
        granum_version: env!("CARGO_PKG_VERSION"),
        extra: extra
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect(),
    };
    serde_json::to_string(&m).expect("metadata of numbers and strings serialises")
}

/// Why the fields could not be written.
#[derive(Debug, thiserror::Error)]
pub enum FieldsOutError {
    /// The NPZ archive could not be built.
    #[error(transparent)]
    Npz(#[from] granum_io::npz::NpzError),
    /// The VTI image could not be built.
    #[error(transparent)]
    Vti(#[from] granum_io::vti::VtiError),
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] granum_io::container::ContainerError),
}

/// Writes every output of one set of fields into `dir` (each file atomically).
pub fn write_all(dir: &Path, fields: &Fields, meta_json: &str) -> Result<(), FieldsOutError> {
    use granum_io::container::write_file_atomic;
    use granum_io::npz::{npz_bytes, NpyArray};
    use granum_io::vti::{vti_bytes, ImageGrid, VtiArray, VtiFormat};
    let arrays = fields.arrays();
    let npy: Vec<NpyArray> = arrays
        .iter()
        .map(|a| NpyArray {
            name: &a.name,
            shape: &a.shape,
            data: a.data,
        })
        .collect();
    let bytes = npz_bytes(&npy, Some(meta_json))?;
    write_file_atomic(&RunDir::new(dir).fields_npz(), |w| w.write_all(&bytes))?;

    // ParaView image data: the grid's points in 3-D (y collapsed to one layer)
    let g = &fields.grid;
    let n = g.n();
    let spec = g.spec();
    let h = g.spacing();
    let grid = ImageGrid {
        dims: n,
        origin: [
            spec.domain.lo[0] + 0.5 * h[0],
            if spec.resolved[1] {
                spec.domain.lo[1] + 0.5 * h[1]
            } else {
                0.0
            },
            spec.domain.lo[2] + 0.5 * h[2],
        ],
        spacing: [h[0], if spec.resolved[1] { h[1] } else { 1.0 }, h[2]],
    };
    let se_names: Vec<String> = fields
        .fields
        .iter()
        .map(|f| format!("{}_se", f.name))
        .collect();
    let mut vti: Vec<VtiArray> = Vec::with_capacity(2 * fields.fields.len());
    for (f, se) in fields.fields.iter().zip(&se_names) {
        let components = f.n_components();
        vti.push(VtiArray {
            name: f.name,
            components,
            data: &f.values,
        });
        vti.push(VtiArray {
            name: se,
            components,
            data: &f.std_error,
        });
    }
    let bytes = vti_bytes(&grid, &vti, VtiFormat::RawAppended)?;
    write_file_atomic(&RunDir::new(dir).fields_vti(), |w| w.write_all(&bytes))?;

    write_profiles_csv(&RunDir::new(dir).profiles(), fields)?;
    Ok(())
}

/// Profiles across x averaged over all z rows of the grid: one column per
/// scalar component of every field, with its standard error.
pub fn write_profiles_csv(
    path: &Path,
    fields: &Fields,
) -> Result<(), granum_io::container::ContainerError> {
    let x = fields
        .axes
        .first()
        .map(|a| a.values.clone())
        .unwrap_or_default();
    let nz = fields.axes.get(1).map_or(1, |a| a.values.len());
    let nx = x.len();
    let mut header = vec!["x".to_string()];
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for f in &fields.fields {
        let nc = f.n_components();
        for k in 0..nc {
            let suffix = if nc > 1 {
                format!("_{k}")
            } else {
                String::new()
            };
            header.push(format!("{}{suffix}", f.name));
            header.push(format!("{}{suffix}_se", f.name));
            let (v, se) = (f.component(k), f.component_se(k));
            let mut mean = vec![0.0; nx];
            let mut mse = vec![0.0; nx];
            for ix in 0..nx {
                for iz in 0..nz {
                    mean[ix] += v[ix * nz + iz] / nz as f64;
                    mse[ix] += se[ix * nz + iz] / nz as f64;
                }
            }
            cols.push(mean);
            cols.push(mse);
        }
    }
    let to_mem = "writing CSV to memory";
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&header).expect(to_mem);
    for ix in 0..nx {
        let mut cells = vec![x[ix].to_string()];
        cells.extend(cols.iter().map(|c| c[ix].to_string()));
        w.write_record(&cells).expect(to_mem);
    }
    let text = w.into_inner().expect(to_mem);
    granum_io::container::write_file_atomic(path, |w| w.write_all(&text))
}

#[cfg(test)]
mod tests {
    use super::*;
    use granum_cg::Domain;

    #[test]
    fn metadata_is_valid_json_with_names_escaped_and_non_finite_as_null() {
        let meta = FieldsMeta {
            kernel: "gaussian".into(),
            width: 0.5,
            cutoff: 1.5,
            coordinates: "XZ".into(),
            window: [1000.0, f64::NAN],
            n_samples: 12,
            n_blocks: 3,
            n_blocks_used: 3,
            block_samples: vec![4, 4, 4],
            first_sample_time: 1000.0,
            last_sample_time: 0.1 + 0.2,
            divisor: 20.0,
            domain: Domain {
                lo: [-15.0, 0.0, 0.0],
                hi: [15.0, 20.0, 30.0],
            },
        };
        let text = meta_json(&meta, &[("scenario", "a \"quoted\" name\n".into())]);
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["scenario"], "a \"quoted\" name\n");
        assert!(v["window"][1].is_null());
        assert_eq!(v["last_sample_time"].as_f64().unwrap(), 0.1 + 0.2);
        assert_eq!(v["block_samples"], serde_json::json!([4, 4, 4]));
        assert_eq!(v["domain_hi"][2], 30.0);
        assert_eq!(v["granum_version"], env!("CARGO_PKG_VERSION"));
    }
}
