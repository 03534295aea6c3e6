//! The commented TOML writer: every key with the key table's description above it,
//! for `granum preset` ([`preset_toml`]) and the run directory
//! ([`Scenario::resolved_toml`]).

use super::keys::{Value, KEYS};
use super::schema::{Preset, Scenario};

/// The preset as a fully commented TOML text (every key with its meaning and unit)
/// that parses back to exactly [`Preset::scenario`].
pub fn preset_toml(preset: Preset) -> String {
    let header = format!(
        "# granum scenario, preset `{}`: {}.\n# Write your own with `granum preset {} > cell.toml` and edit it.\n",
        preset.name(),
        preset.description(),
        preset.name()
    );
    write_commented(&preset.scenario(), &header)
}

impl Scenario {
    /// Every field, defaults included, as a commented TOML text that parses back to
    /// this scenario (for the run directory). Derived quantities are listed in the
    /// header comment.
    pub fn resolved_toml(&self) -> String {
        let mut header = format!(
            "# granum scenario `{}`, resolved: every field is written, defaults included.\n",
            self.name
        );
        if self.check().is_empty() {
            header.push_str(&format!(
                "# Derived: n_flow = {}, n_wall_stage = {}, r_min = {}, r_max = {},\n\
                 #          mean mass = {}, t_c = {}, dt = {}.\n",
                self.n_flow(),
                self.n_wall_stage(),
                self.r_min(),
                self.r_max(),
                self.mean_mass(),
                self.collision_time(),
                self.time_step()
            ));
        }
        write_commented(self, &header)
    }
}

/// A TOML float that reads back to the same bits (`{:?}` is shortest round-trip).
fn toml_f64(x: f64) -> String {
    if x.is_nan() {
        "nan".to_string()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.to_string()
    } else {
        format!("{x:?}")
    }
}

fn spell(value: Value) -> String {
    match value {
        Value::Float(x) => toml_f64(x),
        Value::Int(n) => n.to_string(),
        Value::Bool(b) => b.to_string(),
        Value::Str(s) => toml::Value::String(s).to_string(),
        Value::Auto => "\"auto\"".to_string(),
    }
}

/// `words` as `# ` comment lines of at most `width` characters where the words allow.
fn comment_lines(words: &str, width: usize) -> String {
    let mut out = String::new();
    let mut line = String::from("#");
    for word in words.split_whitespace() {
        if line.len() > 1 && line.len() + 1 + word.len() > width {
            out.push_str(&line);
            out.push('\n');
            line = String::from("#");
        }
        line.push(' ');
        line.push_str(word);
    }
    out.push_str(&line);
    out.push('\n');
    out
}

/// The general part of the header: units and the keys that must be written.
fn preamble() -> String {
    let required: Vec<&str> = KEYS.iter().filter(|k| k.required).map(|k| k.path).collect();
    comment_lines(
        &format!(
            "Units: length d (mean-volume diameter), mass m (mean particle mass), g = 1, time \
             sqrt(d/g). Any key not listed as required below may be left out: it then takes the \
             paper's value. Required: {}.",
            required.join(", ")
        ),
        80,
    )
}

fn write_commented(s: &Scenario, header: &str) -> String {
    let mut text = String::from(header);
    text.push_str(&preamble());
    text.push('\n');
    for key in KEYS {
        match key.value {
            None => text.push_str(&format!("\n# {}\n[{}]\n", key.doc(), key.path)),
            Some(value) => text.push_str(&format!(
                "# {}\n{} = {}\n",
                key.doc(),
                key.name(),
                spell(value(s))
            )),
        }
    }
    text
}
