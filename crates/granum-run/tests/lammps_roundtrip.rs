//! LAMMPS data import/export round trip on the speed reference state
//! (bench/lammps/settled.data, described in bench/lammps/README.md).

use granum_run::reference::{lammps_from_particles, particles_from_lammps};

#[test]
fn reference_state_round_trips_through_granum_particles() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench/lammps/settled.data");
    // part of the repository: a missing file fails the test
    assert!(path.is_file(), "{} not found", path.display());
    let data = granum_io::lammps::LammpsData::read(&path).unwrap();
    let p = particles_from_lammps(&data, 0.0);
    assert_eq!(p.len(), 19920);
    assert_eq!(p.n_free(), 18000);
    let back = lammps_from_particles(&p, data.bounds, &data.title);
    let mut orig = data.atoms.clone();
    orig.sort_by_key(|a| a.id);
    assert_eq!(back.atoms.len(), orig.len());
    for (a, b) in orig.iter().zip(&back.atoms) {
        assert_eq!(a.id, b.id);
        assert_eq!(a.atom_type, b.atom_type);
        assert_eq!(a.diameter.to_bits(), b.diameter.to_bits());
        assert_eq!(a.position, b.position);
        // density -> mass -> density: two roundings
        assert!((a.density - b.density).abs() <= 4.0 * f64::EPSILON * a.density);
    }
    // and through the text format again, bit for bit
    let text = back.to_text().unwrap();
    let again = granum_io::lammps::LammpsData::parse(&text, "roundtrip").unwrap();
    assert_eq!(again.atoms, back.atoms);
    assert_eq!(again.bounds, back.bounds);
}
