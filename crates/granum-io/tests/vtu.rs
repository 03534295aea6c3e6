//! ParaView snapshots: XML structure, appended-data offsets, values, and the
//! `.pvd` collection.

use granum_io::vtu::{ParticleFrame, Pvd, Snapshot, SnapshotSeries, VtuError};

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    Some(&tag[i..i + tag[i..].find('"')?])
}

struct Parsed {
    xml: String,
    /// (name, type, components, offset)
    arrays: Vec<(String, String, usize, usize)>,
    data: Vec<u8>,
    points: usize,
}

fn parse(bytes: &[u8]) -> Parsed {
    let marker = b"<AppendedData encoding=\"raw\">";
    let m = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .expect("no AppendedData");
    let underscore = m + bytes[m..].iter().position(|&b| b == b'_').unwrap();
    let xml = String::from_utf8(bytes[..underscore].to_vec()).unwrap();
    let tail = b"\n  </AppendedData>\n</VTKFile>\n";
    assert!(
        bytes.ends_with(tail),
        "file does not end with the closing tags"
    );
    let data = bytes[underscore + 1..bytes.len() - tail.len()].to_vec();
    let piece = xml.find("<Piece").unwrap();
    let points: usize = attr(&xml[piece..], "NumberOfPoints")
        .unwrap()
        .parse()
        .unwrap();
    let cells: usize = attr(&xml[piece..], "NumberOfCells")
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(points, cells);
    let mut arrays = Vec::new();
    for chunk in xml.split("<DataArray").skip(1) {
        let tag = &chunk[..chunk.find('>').unwrap()];
        if attr(tag, "format") == Some("appended") {
            arrays.push((
                attr(tag, "Name").unwrap().to_string(),
                attr(tag, "type").unwrap().to_string(),
                attr(tag, "NumberOfComponents").map_or(1, |c| c.parse().unwrap()),
                attr(tag, "offset").unwrap().parse().unwrap(),
            ));
        }
    }
    Parsed {
        xml,
        arrays,
        data,
        points,
    }
}

fn size_of(vtk_type: &str) -> usize {
    match vtk_type {
        "Float64" | "Int64" | "UInt64" => 8,
        "Float32" | "Int32" | "UInt32" => 4,
        "UInt8" => 1,
        t => panic!("unknown type {t}"),
    }
}

fn block<'a>(p: &'a Parsed, name: &str) -> &'a [u8] {
    let (_, _, _, off) = p.arrays.iter().find(|a| a.0 == name).unwrap();
    let n = u64::from_le_bytes(p.data[*off..off + 8].try_into().unwrap()) as usize;
    &p.data[off + 8..off + 8 + n]
}

fn f64s(b: &[u8]) -> Vec<f64> {
    b.chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

type FrameData = (Vec<[f64; 3]>, Vec<f64>, Vec<u64>, Vec<u8>, Vec<[f64; 3]>);

fn frame_data(n: usize) -> FrameData {
    let pos = (0..n)
        .map(|i| [i as f64 - 0.5, 0.25 * i as f64, 1.0 / (i + 1) as f64])
        .collect();
    let rad = (0..n).map(|i| 0.44 + 0.01 * i as f64).collect();
    let id = (0..n as u64).map(|i| 1000 + i).collect();
    let kind = (0..n).map(|i| (i % 2) as u8).collect();
    let v = (0..n)
        .map(|i| [0.0, -0.0125 * i as f64, f64::MIN_POSITIVE])
        .collect();
    (pos, rad, id, kind, v)
}

#[test]
fn vtu_structure_offsets_and_values() {
    for n in [0usize, 1, 7] {
        let (pos, rad, id, kind, v) = frame_data(n);
        let w: Vec<[f64; 3]> = v.iter().map(|x| [x[2], x[1], x[0]]).collect();
        let f: Vec<[f64; 3]> = pos.iter().map(|p| [p[0], 0.0, -1.0]).collect();
        let frame = ParticleFrame {
            time: 123.456,
            position: &pos,
            radius: &rad,
            id: &id,
            kind: &kind,
            velocity: &v,
            angular_velocity: &w,
            force: &f,
        };
        let bytes = frame.snapshot().to_bytes().unwrap();
        let p = parse(&bytes);
        assert_eq!(p.points, n);
        assert!(p
            .xml
            .starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\""));
        assert!(p
            .xml
            .contains("byte_order=\"LittleEndian\" header_type=\"UInt64\""));
        assert!(p
            .xml
            .contains("Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">123.456<"));
        assert!(p
            .xml
            .contains("<PointData Scalars=\"radius\" Vectors=\"velocity\">"));
        for tag in [
            "UnstructuredGrid",
            "Piece",
            "Points",
            "PointData",
            "Cells",
            "FieldData",
        ] {
            assert_eq!(p.xml.matches(&format!("<{tag}")).count(), 1, "{tag}");
            assert_eq!(p.xml.matches(&format!("</{tag}>")).count(), 1, "{tag}");
        }
        let names: Vec<&str> = p.arrays.iter().map(|a| a.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "position",
                "radius",
                "id",
                "kind",
                "velocity",
                "angular_velocity",
                "force",
                "connectivity",
                "offsets",
                "types"
            ]
        );
        // Offsets tile the appended data exactly, each block = u64 count + values.
        let mut expect = 0usize;
        for (name, ty, comps, off) in &p.arrays {
            assert_eq!(*off, expect, "offset of {name}");
            let count = u64::from_le_bytes(p.data[*off..off + 8].try_into().unwrap()) as usize;
            assert_eq!(count, n * comps * size_of(ty), "byte count of {name}");
            expect = off + 8 + count;
        }
        assert_eq!(expect, p.data.len(), "appended data has stray bytes");
        // Values come back bit for bit.
        assert_eq!(f64s(block(&p, "position")), pos.as_flattened());
        assert_eq!(f64s(block(&p, "radius")), rad);
        assert_eq!(f64s(block(&p, "velocity")), v.as_flattened());
        assert_eq!(f64s(block(&p, "angular_velocity")), w.as_flattened());
        assert_eq!(f64s(block(&p, "force")), f.as_flattened());
        let ids: Vec<u64> = block(&p, "id")
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(ids, id);
        assert_eq!(block(&p, "kind"), kind.as_slice());
        let conn: Vec<i64> = block(&p, "connectivity")
            .chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(conn, (0..n as i64).collect::<Vec<_>>());
        let offs: Vec<i64> = block(&p, "offsets")
            .chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(offs, (1..=n as i64).collect::<Vec<_>>());
        assert!(block(&p, "types").iter().all(|&t| t == 1));
    }
}

#[test]
fn custom_arrays_and_errors() {
    let pos = [[0.0; 3]; 3];
    let pressure = [1.0f32, 2.0, 3.0];
    let contacts = [4i32, 5, 6];
    let bytes = Snapshot::new(0.0, &pos)
        .scalar("pressure", &pressure[..])
        .scalar("contacts", &contacts[..])
        .to_bytes()
        .unwrap();
    let p = parse(&bytes);
    assert!(p.xml.contains("type=\"Float32\" Name=\"pressure\""));
    assert!(p.xml.contains("type=\"Int32\" Name=\"contacts\""));
    assert_eq!(block(&p, "pressure"), bytemuck_f32(&pressure));

    let short = [1.0, 2.0];
    let e = Snapshot::new(0.0, &pos)
        .scalar("radius", &short[..])
        .to_bytes()
        .unwrap_err();
    assert!(matches!(e, VtuError::LengthMismatch { .. }));
    assert_eq!(
        e.to_string(),
        "point array `radius` has 2 values, expected 3 (3 points x 1 components)"
    );
    let r = [1.0; 3];
    for bad in ["", "a\"b", "x<y"] {
        let e = Snapshot::new(0.0, &pos)
            .scalar(bad, &r[..])
            .to_bytes()
            .unwrap_err();
        assert!(matches!(e, VtuError::BadName { .. }), "{bad:?}");
    }
    let e = Snapshot::new(0.0, &pos)
        .scalar("r", &r[..])
        .scalar("r", &r[..])
        .to_bytes()
        .unwrap_err();
    assert!(matches!(e, VtuError::BadName { .. }));
}

fn bytemuck_f32(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

#[test]
fn series_updates_the_collection_per_frame_and_survives_reopen() {
    let dir = tempfile::tempdir().unwrap();
    let (pos, rad, id, kind, v) = frame_data(4);
    let mut series = SnapshotSeries::open(dir.path(), "particles").unwrap();
    for (k, t) in [(0u64, 0.0), (1, 10.0), (2, 20.0)] {
        let frame = ParticleFrame {
            time: t,
            position: &pos,
            radius: &rad,
            id: &id,
            kind: &kind,
            velocity: &v,
            angular_velocity: &v,
            force: &v,
        };
        let path = series.write_frame(k, &frame).unwrap();
        assert!(path.exists());
        // The collection on disk always lists every frame written so far.
        let on_disk = Pvd::open(&dir.path().join("particles.pvd")).unwrap();
        assert_eq!(on_disk.entries().len() as u64, k + 1);
    }
    let xml = std::fs::read_to_string(dir.path().join("particles.pvd")).unwrap();
    assert!(xml.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\""));
    assert!(xml.contains(
        "<DataSet timestep=\"10.0\" group=\"\" part=\"0\" file=\"particles_000001.vtu\"/>"
    ));

    // A resumed run reopens the series, drops frames after its checkpoint and
    // rewrites them; no entry is duplicated.
    let mut series = SnapshotSeries::open(dir.path(), "particles").unwrap();
    assert_eq!(series.pvd().entries().len(), 3);
    series.retain_until(10.0).unwrap();
    assert_eq!(series.pvd().entries().len(), 2);
    let frame = ParticleFrame {
        time: 20.0,
        position: &pos,
        radius: &rad,
        id: &id,
        kind: &kind,
        velocity: &v,
        angular_velocity: &v,
        force: &v,
    };
    series.write_frame(2, &frame).unwrap();
    series.write_frame(2, &frame).unwrap();
    let entries = Pvd::open(&dir.path().join("particles.pvd"))
        .unwrap()
        .entries()
        .to_vec();
    let times: Vec<f64> = entries.iter().map(|e| e.0).collect();
    assert_eq!(times, [0.0, 10.0, 20.0]);
    // Only the frames and the collection are in the directory (no temporaries).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 4);
}

#[test]
fn foreign_collection_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.pvd");
    std::fs::write(
        &path,
        "<VTKFile type=\"Collection\"><DataSet file=\"a.vtu\"/></VTKFile>",
    )
    .unwrap();
    let e = Pvd::open(&path).unwrap_err();
    assert!(
        e.to_string().contains("data set 1 has no numeric timestep"),
        "{e}"
    );
    std::fs::write(&path, "garbage").unwrap();
    assert!(matches!(
        Pvd::open(&path).unwrap_err(),
        VtuError::BadCollection { .. }
    ));
    // Names with XML specials are escaped and come back.
    let mut pvd = Pvd::new(&path);
    pvd.add(1.5, "a&b \"c\".vtu");
    pvd.write().unwrap();
    assert_eq!(Pvd::open(&path).unwrap(), pvd);
}
