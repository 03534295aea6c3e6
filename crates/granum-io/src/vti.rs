//! ParaView/VTK XML image data (`.vti`): point data on a regular grid.
//!
//! Layout written (VTK XML format 1.0, little endian, UInt64 block headers):
//!
//! ```text
//! <VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" header_type="UInt64">
//!   <ImageData WholeExtent="0 nx-1 0 ny-1 0 nz-1" Origin="x0 y0 z0" Spacing="hx hy hz">
//!     <Piece Extent="0 nx-1 0 ny-1 0 nz-1">
//!       <PointData Scalars="..." Vectors="..." Tensors="...">
//!         <DataArray type="Float64" Name="..." NumberOfComponents="k" format="appended" offset="o"/>
//!       </PointData>
//!     </Piece>
//!   </ImageData>
//!   <AppendedData encoding="raw">_[u64 byte count][f64 values]...</AppendedData>
//! </VTKFile>
//! ```
//!
//! or, with [`VtiFormat::Ascii`], every array inline as text (`format="ascii"`).
//! Offsets count from the byte after the `_`. VTK orders points with x fastest;
//! the input arrays here are in **C order over (nx, ny, nz, components)**, x
//! slowest, as the CG fields are stored, and are reordered on output. A 2-D
//! field is a grid with `ny = 1` (any spacing in the flat direction). Arrays
//! with 1, 3 or 9 components are scalars, vectors and tensors (row-major
//! 3 × 3) for ParaView; the first of each kind is marked as the active one.

use std::fmt::Write as _;

/// Errors of the VTI writer.
#[derive(Debug, thiserror::Error)]
pub enum VtiError {
    /// The inputs are inconsistent.
    #[error("invalid input: {0}")]
    Invalid(String),
}

/// How array values are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VtiFormat {
    /// Inline text (readable, larger).
    Ascii,
    /// Raw little-endian binary in an appended block (compact, exact).
    RawAppended,
}

/// A regular grid of points: `dims` points per axis from `origin` with `spacing`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageGrid {
    /// Points along x, y, z (each ≥ 1).
    pub dims: [usize; 3],
    /// Position of point (0, 0, 0).
    pub origin: [f64; 3],
    /// Distance between neighbouring points per axis (> 0).
    pub spacing: [f64; 3],
}

/// One named point-data array: `components` values per point, C order over
/// (nx, ny, nz, components).
#[derive(Clone, Copy, Debug)]
pub struct VtiArray<'a> {
    /// Array name.
    pub name: &'a str,
    /// Values per point.
    pub components: usize,
    /// Values.
    pub data: &'a [f64],
}

fn xml_attr(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else if x.is_nan() {
        "nan".into()
    } else if x > 0.0 {
        "inf".into()
    } else {
        "-inf".into()
    }
}

/// Values of `a` in VTK point order (x fastest), components kept together.
fn vtk_order(g: &ImageGrid, a: &VtiArray) -> Vec<f64> {
    let [nx, ny, nz] = g.dims;
    let k = a.components;
    let mut out = Vec::with_capacity(a.data.len());
    for iz in 0..nz {
        for iy in 0..ny {
            for ix in 0..nx {
                let p = ((ix * ny + iy) * nz + iz) * k;
                out.extend_from_slice(&a.data[p..p + k]);
            }
        }
    }
    out
}

/// The `.vti` document as bytes.
pub fn vti_bytes(
    grid: &ImageGrid,
    arrays: &[VtiArray],
    format: VtiFormat,
) -> Result<Vec<u8>, VtiError> {
    let n: usize = grid.dims.iter().product();
    if grid.dims.contains(&0) {
        return Err(VtiError::Invalid(
            "every dimension needs at least one point".into(),
        ));
    }
    if !grid.spacing.iter().all(|&h| h.is_finite() && h > 0.0)
        || !grid.origin.iter().all(|x| x.is_finite())
    {
        return Err(VtiError::Invalid(
            "origin must be finite and spacing positive".into(),
        ));
    }
    let mut names = std::collections::HashSet::new();
    for a in arrays {
        if a.components == 0 || a.data.len() != n * a.components {
            return Err(VtiError::Invalid(format!(
                "array {}: {} values for {n} points × {} components",
                a.name,
                a.data.len(),
                a.components
            )));
        }
        if a.name.is_empty() || !names.insert(a.name) {
            return Err(VtiError::Invalid(format!(
                "array name {:?} is empty or repeated",
                a.name
            )));
        }
    }
    let ext = format!(
        "0 {} 0 {} 0 {}",
        grid.dims[0] - 1,
        grid.dims[1] - 1,
        grid.dims[2] - 1
    );
    let v3 = |v: [f64; 3]| format!("{} {} {}", num(v[0]), num(v[1]), num(v[2]));
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\"?>\n");
    x.push_str("<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
    let _ = writeln!(
        x,
        "  <ImageData WholeExtent=\"{ext}\" Origin=\"{}\" Spacing=\"{}\">",
        v3(grid.origin),
        v3(grid.spacing)
    );
    let _ = writeln!(x, "    <Piece Extent=\"{ext}\">");
    let active = |k: usize| {
        arrays
            .iter()
            .find(|a| a.components == k)
            .map(|a| xml_attr(a.name))
    };
    let mut pd = String::from("      <PointData");
    for (attr, k) in [("Scalars", 1), ("Vectors", 3), ("Tensors", 9)] {
        if let Some(nm) = active(k) {
            let _ = write!(pd, " {attr}=\"{nm}\"");
        }
    }
    pd.push_str(">\n");
    x.push_str(&pd);
    let mut blob: Vec<u8> = Vec::new();
    for a in arrays {
        let vals = vtk_order(grid, a);
        let head = format!(
            "        <DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\"",
            xml_attr(a.name),
            a.components
        );
        match format {
            VtiFormat::Ascii => {
                let _ = writeln!(x, "{head} format=\"ascii\">");
                for row in vals.chunks(a.components.max(1) * 4) {
                    let line: Vec<String> = row.iter().map(|&v| num(v)).collect();
                    let _ = writeln!(x, "          {}", line.join(" "));
                }
                x.push_str("        </DataArray>\n");
            }
            VtiFormat::RawAppended => {
                let _ = writeln!(x, "{head} format=\"appended\" offset=\"{}\"/>", blob.len());
                blob.extend_from_slice(&((vals.len() * 8) as u64).to_le_bytes());
                for v in vals {
                    blob.extend_from_slice(&v.to_le_bytes());
                }
            }
        }
    }
    x.push_str("      </PointData>\n      <CellData/>\n    </Piece>\n  </ImageData>\n");
    let mut out = x.into_bytes();
    if format == VtiFormat::RawAppended {
        out.extend_from_slice(b"  <AppendedData encoding=\"raw\">\n   _");
        out.extend_from_slice(&blob);
        out.extend_from_slice(b"\n  </AppendedData>\n");
    }
    out.extend_from_slice(b"</VTKFile>\n");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (ImageGrid, Vec<f64>, Vec<f64>) {
        let g = ImageGrid {
            dims: [3, 1, 2],
            origin: [-14.7, 0.0, 0.3],
            spacing: [0.6, 1.0, 0.6],
        };
        // C order (ix, iy, iz): value = 10 ix + iz.
        let s: Vec<f64> = (0..3)
            .flat_map(|ix| (0..2).map(move |iz| (10 * ix + iz) as f64))
            .collect();
        let v: Vec<f64> = s.iter().flat_map(|&x| [x, -x, 0.5]).collect();
        (g, s, v)
    }

    #[test]
    fn ascii_structure_and_point_order() {
        let (g, s, v) = sample();
        let arrays = [
            VtiArray {
                name: "density",
                components: 1,
                data: &s,
            },
            VtiArray {
                name: "velocity",
                components: 3,
                data: &v,
            },
        ];
        let b = vti_bytes(&g, &arrays, VtiFormat::Ascii).unwrap();
        let t = String::from_utf8(b).unwrap();
        assert!(t.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\""));
        assert!(t.contains("WholeExtent=\"0 2 0 0 0 1\""));
        assert!(t.contains("Origin=\"-14.7 0.0 0.3\" Spacing=\"0.6 1.0 0.6\""));
        assert!(t.contains("<Piece Extent=\"0 2 0 0 0 1\">"));
        assert!(t.contains("<PointData Scalars=\"density\" Vectors=\"velocity\">"));
        assert_eq!(t.matches("<DataArray").count(), 2);
        assert_eq!(t.matches("</DataArray>").count(), 2);
        assert!(t.trim_end().ends_with("</VTKFile>"));
        // x fastest: (ix, iz) = (0,0), (1,0), (2,0), (0,1), (1,1), (2,1).
        let i = t.find("Name=\"density\"").unwrap();
        let body = &t[t[i..].find('>').unwrap() + i + 1..];
        let vals: Vec<f64> = body[..body.find("</DataArray>").unwrap()]
            .split_whitespace()
            .map(|w| w.parse().unwrap())
            .collect();
        assert_eq!(vals, vec![0.0, 10.0, 20.0, 1.0, 11.0, 21.0]);
    }

    #[test]
    fn raw_appended_offsets_and_values() {
        let (g, s, v) = sample();
        let arrays = [
            VtiArray {
                name: "p",
                components: 1,
                data: &s,
            },
            VtiArray {
                name: "V",
                components: 3,
                data: &v,
            },
        ];
        let b = vti_bytes(&g, &arrays, VtiFormat::RawAppended).unwrap();
        let head_end = b.windows(4).position(|w| w == b"   _").unwrap() + 4;
        let head = std::str::from_utf8(&b[..head_end]).unwrap();
        assert!(head.contains("format=\"appended\" offset=\"0\""));
        // 8-byte header + 6 values.
        assert!(head.contains("format=\"appended\" offset=\"56\""));
        assert!(head.contains("<AppendedData encoding=\"raw\">"));
        let blob = &b[head_end..];
        assert_eq!(u64::from_le_bytes(blob[..8].try_into().unwrap()), 48);
        let f = |i: usize| f64::from_le_bytes(blob[i..i + 8].try_into().unwrap());
        assert_eq!((f(8), f(16), f(24), f(32)), (0.0, 10.0, 20.0, 1.0));
        assert_eq!(u64::from_le_bytes(blob[56..64].try_into().unwrap()), 144);
        // Second point of V in VTK order is (ix=1, iz=0): (10, -10, 0.5).
        assert_eq!((f(64 + 24), f(64 + 32), f(64 + 40)), (10.0, -10.0, 0.5));
        assert!(std::str::from_utf8(&b[b.len() - 30..])
            .unwrap()
            .contains("</AppendedData>\n</VTKFile>"));
    }

    #[test]
    fn invalid_inputs_are_refused() {
        let (g, s, _) = sample();
        assert!(vti_bytes(
            &g,
            &[VtiArray {
                name: "a",
                components: 3,
                data: &s
            }],
            VtiFormat::Ascii
        )
        .is_err());
        let two = [
            VtiArray {
                name: "a",
                components: 1,
                data: &s,
            },
            VtiArray {
                name: "a",
                components: 1,
                data: &s,
            },
        ];
        assert!(vti_bytes(&g, &two, VtiFormat::Ascii).is_err());
        let bad = ImageGrid {
            spacing: [0.0, 1.0, 1.0],
            ..g
        };
        assert!(vti_bytes(&bad, &[], VtiFormat::Ascii).is_err());
    }

    #[test]
    fn ascii_file_is_well_formed_xml() {
        let (g, s, v) = sample();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f.vti");
        let arrays = [
            VtiArray {
                name: "a<b & \"c\"",
                components: 1,
                data: &s,
            },
            VtiArray {
                name: "v",
                components: 3,
                data: &v,
            },
        ];
        std::fs::write(&p, vti_bytes(&g, &arrays, VtiFormat::Ascii).unwrap()).unwrap();
        let ok = std::process::Command::new("python3")
            .args(["-c", "import sys, xml.etree.ElementTree as E; r = E.parse(sys.argv[1]).getroot(); \
                 a = r.findall('.//DataArray'); assert len(a) == 2 and a[0].get('Name') == 'a<b & \"c\"'"])
            .arg(&p)
            .output();
        match ok {
            Ok(o) if o.status.code().is_some() => {
                assert!(
                    o.status.success(),
                    "xml: {}",
                    String::from_utf8_lossy(&o.stderr)
                )
            }
            _ => println!("skipped: python3 not available, XML not parsed"),
        }
    }
}
