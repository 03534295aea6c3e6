//! Property tests of the scenario parser and validator: no input, however
//! mangled, makes them panic.
//!
//! `mutated_presets_never_panic` runs 256 cases: a preset's TOML text with 1 to 6
//! random mutations (mostly value replacements; byte replacement, insertion,
//! deletion; a value replaced by an
//! extreme number, NaN, ±inf, a huge integer, a string, an array, a table, or a key
//! renamed). `arbitrary_bytes_never_panic` runs 256 cases of random bytes and of
//! random lines assembled from TOML fragments. Each case must return `Ok` or a
//! well-formed error, within 2 s; an accepted scenario must also validate and
//! round-trip through `resolved_toml`. 512 cases in all.

use std::time::{Duration, Instant};

use granum_io::scenario::{preset_toml, Preset, Scenario};
use proptest::prelude::*;

const EXTREMES: &[&str] = &[
    "nan",
    "-nan",
    "inf",
    "-inf",
    "+inf",
    "0",
    "0.0",
    "-0.0",
    "-1",
    "-1e308",
    "1e308",
    "1.7976931348623157e308",
    "5e-324",
    "1e-320",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551615",
    "4294967296",
    "1e15",
    "50000001",
    "\"auto\"",
    "\"\"",
    "\"x\"",
    "true",
    "false",
    "[]",
    "[1, 2]",
    "{}",
    "{ a = 1 }",
    "1979-05-27T07:32:00Z",
    "0x7fffffffffffffff",
    "1_000",
    "'auto'",
    "\"\\u0000\"",
];

#[derive(Debug, Clone)]
enum Mutation {
    Replace { at: usize, byte: u8 },
    Insert { at: usize, byte: u8 },
    Delete { at: usize, len: usize },
    Value { line: usize, value: usize },
    Number { line: usize, value: f64 },
    Integer { line: usize, value: i64 },
    RenameKey { line: usize, suffix: u8 },
    DropLine { line: usize },
    DuplicateLine { line: usize },
}

/// Mostly value-level mutations (they reach the validator); byte edits are mostly
/// printable ASCII (they reach the TOML parser rather than the UTF-8 check).
fn mutation() -> impl Strategy<Value = Mutation> {
    let byte = prop_oneof![4 => 0x20u8..0x7f, 1 => any::<u8>()];
    prop_oneof![
        1 => (any::<usize>(), byte.clone()).prop_map(|(at, byte)| Mutation::Replace { at, byte }),
        1 => (any::<usize>(), byte).prop_map(|(at, byte)| Mutation::Insert { at, byte }),
        1 => (any::<usize>(), 1usize..40).prop_map(|(at, len)| Mutation::Delete { at, len }),
        5 => (any::<usize>(), any::<usize>()).prop_map(|(line, value)| Mutation::Value { line, value }),
        3 => (any::<usize>(), any::<f64>()).prop_map(|(line, value)| Mutation::Number { line, value }),
        2 => (any::<usize>(), any::<i64>()).prop_map(|(line, value)| Mutation::Integer { line, value }),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(line, suffix)| Mutation::RenameKey { line, suffix }),
        1 => any::<usize>().prop_map(|line| Mutation::DropLine { line }),
        1 => any::<usize>().prop_map(|line| Mutation::DuplicateLine { line }),
    ]
}

fn key_lines(text: &[u8]) -> Vec<(usize, usize, usize)> {
    // (line start, '=' position, line end) of each `key = value` line.
    let mut out = Vec::new();
    let mut start = 0;
    for (i, &b) in text
        .iter()
        .enumerate()
        .chain(std::iter::once((text.len(), &b'\n')))
    {
        if b == b'\n' {
            let line = &text[start..i];
            if !line.starts_with(b"#") {
                if let Some(eq) = line.windows(3).position(|w| w == b" = ") {
                    out.push((start, start + eq, i));
                }
            }
            start = i + 1;
        }
    }
    out
}

fn line_bounds(text: &[u8], pick: usize) -> Option<(usize, usize)> {
    let mut starts = vec![0];
    starts.extend(
        text.iter()
            .enumerate()
            .filter(|(_, &b)| b == b'\n')
            .map(|(i, _)| i + 1),
    );
    let s = starts[pick % starts.len()];
    let e = text[s..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(text.len(), |i| s + i + 1);
    Some((s, e))
}

fn apply(text: &mut Vec<u8>, m: &Mutation) {
    let n = text.len().max(1);
    match *m {
        Mutation::Replace { at, byte } => {
            if !text.is_empty() {
                let i = at % text.len();
                text[i] = byte;
            }
        }
        Mutation::Insert { at, byte } => text.insert(at % (text.len() + 1), byte),
        Mutation::Delete { at, len } => {
            let i = at % n;
            let j = (i + len).min(text.len());
            if i < j {
                text.drain(i..j);
            }
        }
        Mutation::Value { line, value } => {
            set_value(text, line, EXTREMES[value % EXTREMES.len()].as_bytes())
        }
        Mutation::Number { line, value } => {
            let s = if value.is_nan() {
                "nan".to_string()
            } else if value.is_infinite() {
                if value > 0.0 { "inf" } else { "-inf" }.to_string()
            } else {
                format!("{value:?}")
            };
            set_value(text, line, s.as_bytes())
        }
        Mutation::Integer { line, value } => set_value(text, line, value.to_string().as_bytes()),
        Mutation::RenameKey { line, suffix } => {
            let lines = key_lines(text);
            if !lines.is_empty() {
                let (_, eq, _) = lines[line % lines.len()];
                text.insert(eq, b'a' + suffix % 26);
            }
        }
        Mutation::DropLine { line } => {
            if let Some((s, e)) = line_bounds(text, line) {
                text.drain(s..e);
            }
        }
        Mutation::DuplicateLine { line } => {
            if let Some((s, e)) = line_bounds(text, line) {
                let copy = text[s..e].to_vec();
                text.splice(e..e, copy);
            }
        }
    }
}

fn set_value(text: &mut Vec<u8>, line: usize, value: &[u8]) {
    let lines = key_lines(text);
    if lines.is_empty() {
        return;
    }
    let (_, eq, end) = lines[line % lines.len()];
    text.splice(eq + 3..end, value.iter().copied());
}

fn check(bytes: &[u8]) -> Result<(), TestCaseError> {
    let t0 = Instant::now();
    let result = Scenario::from_toml_slice(bytes, "mutated.toml");
    let elapsed = t0.elapsed();
    prop_assert!(elapsed < Duration::from_secs(2), "took {elapsed:?}");
    match result {
        Ok(s) => {
            prop_assert!(s.validate().is_ok());
            let text = s.resolved_toml();
            let back = Scenario::from_toml_str(&text, "resolved.toml");
            prop_assert!(back.is_ok(), "resolved text refused: {}", back.unwrap_err());
            prop_assert_eq!(back.unwrap(), s);
        }
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(
                msg.starts_with("mutated.toml:"),
                "badly formed error: {msg}"
            );
            prop_assert!(!e.diagnostics().is_empty());
            for d in e.diagnostics() {
                prop_assert!(!d.message.is_empty());
                prop_assert!(d.line >= 1 || d.message.contains("bytes"), "no line: {msg}");
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_presets_never_panic(
        preset in 0usize..3,
        mutations in prop::collection::vec(mutation(), 1..7),
    ) {
        let mut text = preset_toml(Preset::ALL[preset]).into_bytes();
        for m in &mutations {
            apply(&mut text, m);
        }
        check(&text)?;
    }

    #[test]
    fn arbitrary_bytes_never_panic(
        raw in prop::collection::vec(any::<u8>(), 0..512),
        lines in prop::collection::vec(
            (prop::sample::select(vec!["name", "seed", "[box]", "width", "[cg]", "window_start",
                "[contact]", "mu_s", "k_n", "[[a]]", "x.y.z", "\"q\""]),
             prop::sample::select(EXTREMES.to_vec())),
            0..20),
    ) {
        check(&raw)?;
        let text: String = lines.iter().map(|(k, v)| {
            if k.starts_with('[') { format!("{k}\n") } else { format!("{k} = {v}\n") }
        }).collect();
        check(text.as_bytes())?;
    }
}
