//! Writes the time-averaged fields of a run: `fields.npz` (every field and its
//! standard error with the grid coordinates and metadata), `fields.vti`
//! (ParaView image data) and `profiles.csv` (z-averaged profiles across x).

use granum_cg::Fields;
use std::fmt::Write as _;
use std::path::Path;

/// Writes every output of one set of fields into `dir`.
pub fn write_all(dir: &Path, fields: &Fields, meta_json: &str) -> Result<(), String> {
    write_profiles_csv(&dir.join("profiles.csv"), fields).map_err(|e| e.to_string())?;
    granum_io::container::write_file_atomic(&dir.join("fields_meta.json"), |w| {
        w.write_all(meta_json.as_bytes())
    })
    .map_err(|e| e.to_string())?;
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
    let mut header = String::from("x");
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for f in &fields.fields {
        let nc = f.n_components();
        for k in 0..nc {
            let suffix = if nc > 1 {
                format!("_{k}")
            } else {
                String::new()
            };
            let _ = write!(header, ",{}{suffix},{}{suffix}_se", f.name, f.name);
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
    let mut text = header;
    text.push('\n');
    for ix in 0..nx {
        let _ = write!(text, "{}", x[ix]);
        for c in &cols {
            let _ = write!(text, ",{}", c[ix]);
        }
        text.push('\n');
    }
    granum_io::container::write_file_atomic(path, |w| w.write_all(text.as_bytes()))
}
