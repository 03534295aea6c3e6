//! Tests that tie the key table to the schema, the presets, the parser and the
//! validator.

use super::keys::{doc, Value, KEYS};
use super::limits::{MAX_STABLE_DT_OVER_TC, MIN_BLOCKS};
use super::schema::{Preset, Scenario};
use super::write::preset_toml;

/// `text` with the line of `path` (found inside its table) removed, or its value
/// replaced by `value`.
fn edit(text: &str, path: &str, value: Option<&str>) -> String {
    let (table, name) = path.rsplit_once('.').unwrap_or(("", path));
    let mut section = String::new();
    let mut found = false;
    let mut out = Vec::new();
    for line in text.lines() {
        if let Some(s) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            section = s.to_string();
        }
        if section == table && line.starts_with(&format!("{name} = ")) {
            found = true;
            if let Some(v) = value {
                out.push(format!("{name} = {v}"));
            }
            continue;
        }
        out.push(line.to_string());
    }
    assert!(found, "{path} not in the text");
    out.join("\n")
}

#[test]
fn every_key_follows_its_table_once() {
    let mut table = "";
    let mut seen = std::collections::HashSet::new();
    for key in KEYS {
        assert!(seen.insert(key.path), "{} twice", key.path);
        assert!(!key.meaning.is_empty(), "{} has no meaning", key.path);
        if key.is_table() {
            assert!(!key.path.contains('.'), "table {}", key.path);
            table = key.path;
        } else {
            let own = key.path.rsplit_once('.').map_or("", |(t, _)| t);
            assert_eq!(own, table, "{} is written under [{table}]", key.path);
        }
    }
}

/// The paper's value in the table (its leading number, `a/b` or the number after
/// `=`) is the value of the paper preset, or of its derived count for `"auto"`.
#[test]
fn paper_values_are_those_of_the_paper_preset() {
    let paper = Preset::Paper.scenario();
    let mut checked = 0;
    for key in KEYS.iter().filter(|k| !k.paper.is_empty()) {
        let text = key.paper.split(',').next().unwrap();
        let text = text.rsplit(" = ").next().unwrap().trim();
        let expected = match text.split_once('/') {
            Some((a, b)) => a.parse::<f64>().unwrap() / b.parse::<f64>().unwrap(),
            None => text.parse::<f64>().unwrap(),
        };
        let actual = match (key.value.unwrap())(&paper) {
            Value::Float(x) => x,
            Value::Int(n) => n as f64,
            Value::Auto if key.path == "particles.n_flow" => paper.n_flow() as f64,
            Value::Auto if key.path == "particles.n_wall_stage" => paper.n_wall_stage() as f64,
            _ => panic!("{}: no number to compare with", key.path),
        };
        assert!(
            (actual - expected).abs() <= 1e-4 * expected.abs(),
            "{}: table says paper {}, the paper preset has {actual}",
            key.path,
            key.paper
        );
        checked += 1;
    }
    assert!(checked >= 25, "only {checked} paper values");
}

#[test]
fn limits_quoted_in_the_table_are_the_limits() {
    assert!(doc("time.allow_unstable_dt").contains(&format!("beyond {MAX_STABLE_DT_OVER_TC}")));
    assert!(doc("cg.n_blocks").contains(&format!("at least {MIN_BLOCKS}")));
}

/// A key flagged required is refused when left out; any other key takes its default.
#[test]
fn required_flags_match_the_parser() {
    let text = preset_toml(Preset::Smoke);
    for key in KEYS.iter().filter(|k| !k.is_table()) {
        let result = Scenario::from_toml_str(&edit(&text, key.path, None), "cut.toml");
        if key.required {
            let e = result.expect_err(key.path).to_string();
            assert!(e.contains("required key"), "{}: {e}", key.path);
            assert!(e.contains(&doc(key.path)), "{}: {e}", key.path);
        } else {
            result.unwrap_or_else(|e| panic!("{} left out: {e}", key.path));
        }
    }
    let required: Vec<&str> = KEYS.iter().filter(|k| k.required).map(|k| k.path).collect();
    let header = text.replace("\n# ", " ");
    assert!(
        header.contains(&format!("Required: {}.", required.join(", "))),
        "{header}"
    );
}

/// Out-of-range values are refused with a message that ends with the key's
/// description from the table.
#[test]
fn validator_messages_end_with_the_key_description() {
    let text = preset_toml(Preset::Quick);
    let scenario = Preset::Quick.scenario();
    let mut checked = 0;
    for key in KEYS.iter().filter(|k| !k.is_table()) {
        let bad = match (key.value.unwrap())(&scenario) {
            Value::Float(_) => "nan",
            Value::Int(_) if key.path != "seed" => "0",
            Value::Auto => "-1",
            Value::Str(_) => "\"../x\"",
            _ => continue,
        };
        let e = Scenario::from_toml_str(&edit(&text, key.path, Some(bad)), "bad.toml")
            .expect_err(key.path);
        let d = e
            .diagnostics()
            .iter()
            .find(|d| d.key == key.path)
            .unwrap_or_else(|| panic!("{} = {bad}: no diagnostic at the key: {e}", key.path));
        assert!(
            d.message.ends_with(&doc(key.path)),
            "{} = {bad}: {}",
            key.path,
            d.message
        );
        checked += 1;
    }
    assert!(checked >= 40, "only {checked} keys checked");
}

/// The commented TOML carries each key's description right above the key.
#[test]
fn preset_comments_are_the_table_descriptions() {
    let text = preset_toml(Preset::Paper);
    for key in KEYS {
        let line = if key.is_table() {
            format!("[{}]", key.path)
        } else {
            format!("{} = ", key.name())
        };
        let comment = format!("# {}", key.doc());
        let lines: Vec<&str> = text.lines().collect();
        assert!(
            lines
                .windows(2)
                .any(|w| w[0] == comment && w[1].starts_with(&line)),
            "{}: `{comment}` is not above `{line}`",
            key.path
        );
    }
}
