//! The checksummed container: round trip, truncation, bit flips, kind and version
//! checks, failed writes, and the payload encoder/decoder.

use std::io;
use std::path::Path;

use granum_io::container::{
    self, crc64, ContainerError, DecodeError, Decoder, Encoder, HEADER_LEN,
};

fn sample_payload() -> Vec<u8> {
    let mut e = Encoder::new();
    e.put_tag(b"TEST");
    e.put_u64(19920);
    e.put_f64(-0.0);
    e.put_f64(f64::from_bits(0x7ff8_0000_dead_beef)); // a NaN with a payload
    e.put_str("split-bottom");
    e.put_f64_slice(&[1.5, -2.25, 1e-300]);
    e.put_vec3_slice(&[[1.0, 2.0, 3.0]]);
    e.put_bool(true);
    e.into_bytes()
}

#[test]
fn round_trip_is_bit_exact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.ckpt");
    let payload = sample_payload();
    container::write_atomic(&path, "checkpoint", 2, &payload).unwrap();
    assert_eq!(
        std::fs::metadata(&path).unwrap().len() as usize,
        HEADER_LEN + payload.len()
    );
    assert_eq!(
        container::read(&path, "checkpoint", &[1, 2]).unwrap(),
        payload
    );
    let (v, p) = container::read_versioned(&path, "checkpoint", &[1, 2]).unwrap();
    assert_eq!((v, p), (2, payload.clone()));

    let mut d = Decoder::new(&payload);
    d.expect_tag(b"TEST").unwrap();
    assert_eq!(d.get_u64().unwrap(), 19920);
    assert_eq!(d.get_f64().unwrap().to_bits(), (-0.0f64).to_bits());
    assert_eq!(d.get_f64().unwrap().to_bits(), 0x7ff8_0000_dead_beef);
    assert_eq!(d.get_str().unwrap(), "split-bottom");
    assert_eq!(d.get_f64_vec().unwrap(), vec![1.5, -2.25, 1e-300]);
    assert_eq!(d.get_vec3_vec().unwrap(), vec![[1.0, 2.0, 3.0]]);
    assert!(d.get_bool().unwrap());
    d.finish().unwrap();

    // An empty payload is fine, too; no temporary files are left behind.
    container::write_atomic(&path, "samples", 1, &[]).unwrap();
    assert!(container::read(&path, "samples", &[1]).unwrap().is_empty());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

/// Cuts a small file at every length from 0 to len-1: each one is refused.
#[test]
fn every_truncation_is_detected() {
    let dir = tempfile::tempdir().unwrap();
    let full = container::encode("checkpoint", 1, &sample_payload()).unwrap();
    let path = dir.path().join("t.ckpt");
    for len in 0..full.len() {
        std::fs::write(&path, &full[..len]).unwrap();
        let e = container::read(&path, "checkpoint", &[1]).unwrap_err();
        assert!(e.is_damaged(), "length {len}: {e}");
        assert!(e.to_string().starts_with(&path.display().to_string()));
        if len >= 8 {
            assert!(
                matches!(e, ContainerError::Truncated { .. }),
                "length {len}: {e}"
            );
        }
    }
    // And one byte too many.
    let mut longer = full.clone();
    longer.push(0);
    std::fs::write(&path, &longer).unwrap();
    let e = container::read(&path, "checkpoint", &[1]).unwrap_err();
    assert!(matches!(e, ContainerError::TrailingBytes { .. }), "{e}");
    println!("{} truncation lengths tried, all detected", full.len() + 1);
}

/// Flips every single bit of a small file: each one is refused.
#[test]
fn every_single_bit_flip_is_detected() {
    let full = container::encode("checkpoint", 1, &sample_payload()).unwrap();
    let path = Path::new("flipped.ckpt");
    let mut tried = 0;
    for byte in 0..full.len() {
        for bit in 0..8 {
            let mut b = full.clone();
            b[byte] ^= 1 << bit;
            let e = container::decode(path, &b, "checkpoint", &[1]).unwrap_err();
            let expected_kind = match byte {
                0..8 => matches!(e, ContainerError::NotContainer { .. }),
                8..56 => matches!(e, ContainerError::HeaderCorrupt { .. }),
                _ => matches!(e, ContainerError::PayloadCorrupt { .. }),
            };
            assert!(expected_kind, "byte {byte} bit {bit}: {e}");
            tried += 1;
        }
    }
    assert_eq!(tried, 8 * full.len());
    println!("{tried} single-bit flips tried, all detected");
}

#[test]
fn crc64_catches_every_double_bit_flip_in_a_short_payload() {
    let payload: Vec<u8> = (0..24u8).collect();
    let good = crc64(&payload);
    let bits = payload.len() * 8;
    for i in 0..bits {
        for j in i + 1..bits {
            let mut p = payload.clone();
            p[i / 8] ^= 1 << (i % 8);
            p[j / 8] ^= 1 << (j % 8);
            assert_ne!(crc64(&p), good, "bits {i} and {j}");
        }
    }
}

#[test]
fn wrong_kind_and_version_are_refused_with_the_file_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.bin");
    container::write_atomic(&path, "samples", 3, b"abc").unwrap();
    let e = container::read(&path, "checkpoint", &[3]).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}: holds `samples` data, expected `checkpoint`",
            path.display()
        )
    );
    assert!(!e.is_damaged());
    let e = container::read(&path, "samples", &[1, 2]).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}: `samples` version 3 is not supported, expected version one of 1, 2",
            path.display()
        )
    );
    let e = container::read(&path, "samples", &[4]).unwrap_err();
    assert!(e.to_string().ends_with("expected version 4"), "{e}");

    std::fs::write(&path, b"# this is a text file, not a container\n").unwrap();
    let e = container::read(&path, "samples", &[3]).unwrap_err();
    assert!(matches!(e, ContainerError::NotContainer { .. }));
    let e = container::read(&dir.path().join("missing"), "samples", &[3]).unwrap_err();
    assert!(e.to_string().contains("missing: cannot read"), "{e}");
}

#[test]
fn invalid_kinds_are_refused_before_writing() {
    let dir = tempfile::tempdir().unwrap();
    for kind in ["", "a kind", "seventeen-chars-x", "ckpt\0"] {
        let e = container::write_atomic(&dir.path().join("x"), kind, 1, b"").unwrap_err();
        assert!(matches!(e, ContainerError::InvalidKind { .. }), "{kind:?}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// A writer that fails part-way (a full disk) leaves the previous file intact and no
/// temporary file behind; tried at every cut point of the header and some of the
/// payload.
#[test]
fn failed_write_leaves_the_previous_file_intact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("state.ckpt");
    container::write_atomic(&path, "checkpoint", 1, b"generation 1").unwrap();
    let before = std::fs::read(&path).unwrap();
    let new_payload = vec![7u8; 10_000];
    let total = HEADER_LEN + new_payload.len();
    let mut cuts: Vec<usize> = (0..=HEADER_LEN).collect();
    cuts.extend([100, 5_000, total - 1]);
    for &cut in &cuts {
        let mut written = 0usize;
        let e = container::write_atomic_with(&path, "checkpoint", 1, &new_payload, |w, chunk| {
            let room = cut.saturating_sub(written).min(chunk.len());
            w.write_all(&chunk[..room])?;
            written += room;
            if room < chunk.len() {
                return Err(io::Error::new(
                    io::ErrorKind::StorageFull,
                    "injected: disk full",
                ));
            }
            Ok(())
        })
        .unwrap_err();
        assert!(e.to_string().contains("injected: disk full"), "{e}");
        assert!(
            e.to_string().starts_with(&path.display().to_string()),
            "{e}"
        );
        assert_eq!(std::fs::read(&path).unwrap(), before, "cut at {cut}");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "temporary left at {cut}"
        );
    }
    assert_eq!(
        container::read(&path, "checkpoint", &[1]).unwrap(),
        b"generation 1"
    );
    println!(
        "{} injected write failures, previous file intact in all",
        cuts.len()
    );
}

/// Makes `dir` refuse new files: without privileges by its permissions; with
/// them (root ignores permissions) by mounting a tmpfs there and remounting
/// it read-only once `prepare` has written into it. Returns a guard that
/// undoes it, or None (with the reason on stderr) when neither works.
#[cfg(unix)]
fn read_only_dir(dir: &std::path::Path, prepare: impl FnOnce()) -> Option<impl Drop> {
    use std::os::unix::fs::PermissionsExt;
    use std::process::Command;
    enum Undo {
        Permissions(std::path::PathBuf),
        Mount(std::path::PathBuf),
    }
    impl Drop for Undo {
        fn drop(&mut self) {
            match self {
                Undo::Permissions(d) => {
                    let _ = std::fs::set_permissions(&*d, std::fs::Permissions::from_mode(0o755));
                }
                Undo::Mount(d) => {
                    let _ = Command::new("umount").arg(&*d).status();
                }
            }
        }
    }
    let probe = dir.join("probe");
    std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o555)).unwrap();
    if std::fs::write(&probe, b"").is_err() {
        // permissions are honoured: write the previous file with them relaxed
        std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o755)).unwrap();
        prepare();
        std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o555)).unwrap();
        return Some(Undo::Permissions(dir.to_path_buf()));
    }
    let _ = std::fs::remove_file(&probe);
    std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o755)).unwrap();
    let run = |args: &[&str]| {
        Command::new("mount")
            .args(args)
            .arg(dir)
            .status()
            .is_ok_and(|s| s.success())
    };
    if !run(&["-t", "tmpfs", "-o", "size=64k", "tmpfs"]) {
        eprintln!(
            "skipped: directory permissions are ignored here (root) and no tmpfs can be \
             mounted to make a read-only directory"
        );
        return None;
    }
    let undo = Undo::Mount(dir.to_path_buf());
    prepare();
    if !run(&["-o", "remount,ro"]) {
        eprintln!("skipped: the tmpfs could not be remounted read-only");
        return None;
    }
    Some(undo)
}

#[cfg(unix)]
#[test]
fn read_only_directory_leaves_the_previous_file_intact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("state.ckpt");
    let Some(_undo) = read_only_dir(dir.path(), || {
        container::write_atomic(&path, "checkpoint", 1, b"old").unwrap();
    }) else {
        return;
    };
    let e = container::write_atomic(&path, "checkpoint", 1, b"new").unwrap_err();
    assert!(
        e.to_string().contains("cannot create a temporary file"),
        "{e}"
    );
    assert_eq!(container::read(&path, "checkpoint", &[1]).unwrap(), b"old");
}

#[test]
fn stale_temporaries_are_removed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("state.ckpt");
    container::write_atomic(&path, "checkpoint", 1, b"x").unwrap();
    std::fs::write(dir.path().join(".state.ckpt.tmp-granum-123-0"), b"half").unwrap();
    std::fs::write(dir.path().join("other"), b"keep").unwrap();
    assert_eq!(container::remove_stale_temporaries(&path).unwrap(), 1);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn decoder_errors_on_every_underrun() {
    let payload = sample_payload();
    for cut in 0..payload.len() {
        let p = &payload[..cut];
        let mut d = Decoder::new(p);
        let r = (|| -> Result<(), DecodeError> {
            d.expect_tag(b"TEST")?;
            d.get_u64()?;
            d.get_f64()?;
            d.get_f64()?;
            d.get_str()?;
            d.get_f64_vec()?;
            d.get_vec3_vec()?;
            d.get_bool()?;
            d.finish()
        })();
        assert!(
            matches!(r, Err(DecodeError::Underrun { .. })),
            "cut {cut}: {r:?}"
        );
    }
}

#[test]
fn decoder_refuses_absurd_lengths_without_allocating() {
    let mut e = Encoder::new();
    e.put_u64(u64::MAX / 4);
    let b = e.into_bytes();
    let err = Decoder::new(&b).get_f64_vec().unwrap_err();
    assert!(matches!(
        err,
        DecodeError::Underrun { .. } | DecodeError::TooLarge { .. }
    ));
    let mut e = Encoder::new();
    e.put_u64(u64::MAX);
    let b = e.into_bytes();
    assert!(matches!(
        Decoder::new(&b).get_vec3_vec().unwrap_err(),
        DecodeError::TooLarge { .. }
    ));
    let err = Decoder::new(&[2]).get_bool().unwrap_err();
    assert_eq!(err.to_string(), "the bool at byte 0 is 2, expected 0 or 1");
    let mut d = Decoder::new(b"ABCDx");
    assert!(d.expect_tag(b"ABCE").is_err());
    let mut d = Decoder::new(b"ABCDx");
    d.expect_tag(b"ABCD").unwrap();
    assert_eq!(
        d.finish().unwrap_err().to_string(),
        "1 unread bytes after byte 4"
    );
    let path = Path::new("run/ckpt");
    let wrapped = ContainerError::decode(path, err);
    assert_eq!(
        wrapped.to_string(),
        "run/ckpt: cannot decode the payload: the bool at byte 0 is 2, expected 0 or 1"
    );
}

#[test]
fn all_slice_kinds_round_trip() {
    let mut e = Encoder::with_capacity(64);
    e.put_u8(9);
    e.put_u32(0xdead_beef);
    e.put_i64(-5);
    e.put_usize(77);
    e.put_bytes(&[1, 2, 3]);
    e.put_u64_slice(&[u64::MAX, 0]);
    e.put_u32_slice(&[1, 2, 3]);
    assert!(!e.is_empty());
    let b = e.into_bytes();
    let mut d = Decoder::new(&b);
    assert_eq!(d.get_u8().unwrap(), 9);
    assert_eq!(d.get_u32().unwrap(), 0xdead_beef);
    assert_eq!(d.get_i64().unwrap(), -5);
    assert_eq!(d.get_usize().unwrap(), 77);
    assert_eq!(d.get_bytes().unwrap(), &[1, 2, 3]);
    assert_eq!(d.get_u64_vec().unwrap(), vec![u64::MAX, 0]);
    assert_eq!(d.get_u32_vec().unwrap(), vec![1, 2, 3]);
    assert_eq!(d.remaining(), 0);
    d.finish().unwrap();
}

/// A rename that fails (the target is a non-empty directory, which even root cannot
/// replace by a file) removes the temporary file and leaves the target alone.
#[test]
fn failed_rename_removes_the_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("occupied");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("inside"), b"keep").unwrap();
    let e = container::write_atomic(&target, "checkpoint", 1, b"new").unwrap_err();
    assert!(
        e.to_string()
            .contains("cannot rename the temporary file over it"),
        "{e}"
    );
    assert_eq!(std::fs::read(target.join("inside")).unwrap(), b"keep");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}
