//! Writes the time-averaged fields of a run: `fields.npz` (every field and its
//! standard error with the grid coordinates and metadata), `fields.vti`
//! (ParaView image data) and `profiles.csv` (z-averaged profiles across x).

use crate::rundir::RunDir;
use granum_cg::Fields;
use std::path::Path;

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
