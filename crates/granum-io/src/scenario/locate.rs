//! Locating a problem in the source text: the line, column and snippet of a key's
//! value, and diagnostics made from the TOML parser's errors (with the key's meaning
//! from the key table and a "did you mean" for a misspelt key).

use std::ops::Range;

use super::errors::Diagnostic;
use super::keys;

/// 1-based line and character column of byte `offset` in `text`.
pub(super) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = floor_char_boundary(text, offset);
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = text[line_start..offset].chars().count() + 1;
    (line, column)
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// A diagnostic for `span` of `text`, with the source line and a caret when the span
/// is known and the line is short enough to show.
pub(super) fn locate(text: &str, span: Range<usize>, key: String, message: String) -> Diagnostic {
    let start = floor_char_boundary(text, span.start);
    let end = floor_char_boundary(text, span.end.max(start));
    let (line, column) = line_col(text, start);
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let source_line = text[line_start..line_end].trim_end_matches('\r');
    let width = text[start..end.min(line_end)].chars().count();
    let snippet = if (span.end > span.start || span.start > 0) && source_line.chars().count() <= 200
    {
        Some((source_line.to_string(), column - 1, width))
    } else {
        None
    };
    Diagnostic {
        line,
        column,
        key,
        message,
        snippet,
    }
}

type DeTable<'i> = toml::de::DeTable<'i>;
type DeValue<'i> = toml::de::DeValue<'i>;

/// The span of `path`'s value; when the key is absent, the span of the deepest table
/// header present (or 0..0) and `true`.
pub(super) fn key_span(root: &DeTable<'_>, path: &str) -> (Range<usize>, bool) {
    let mut table = root;
    let mut fallback = 0..0;
    let mut parts = path.split('.').peekable();
    while let Some(part) = parts.next() {
        let Some((k, v)) = table.iter().find(|(k, _)| k.get_ref().as_ref() == part) else {
            return (fallback, true);
        };
        if parts.peek().is_none() {
            return (v.span(), false);
        }
        fallback = k.span();
        match v.get_ref() {
            DeValue::Table(t) => table = t,
            _ => return (v.span(), false),
        }
    }
    (fallback, true)
}

/// The dotted key path of the deepest key or value whose span holds `at`. Tables
/// opened by a `[header]` do not span their body, so every table is searched.
fn path_at(table: &DeTable<'_>, at: usize, path: &mut Vec<String>) -> bool {
    for (k, v) in table.iter() {
        path.push(k.get_ref().to_string());
        if let DeValue::Table(t) = v.get_ref() {
            if path_at(t, at, path) {
                return true;
            }
        }
        let (ks, vs) = (k.span(), v.span());
        if ks.contains(&at) || vs.contains(&at) {
            return true;
        }
        path.pop();
    }
    false
}

/// A diagnostic for an error of the typed deserialisation (a missing, unknown or
/// mistyped key), located at the key and explained with the key table's text.
pub(super) fn serde_diagnostic(text: &str, doc: &DeTable<'_>, e: &toml::de::Error) -> Diagnostic {
    let span = e.span().unwrap_or(0..0);
    let mut path = Vec::new();
    path_at(doc, span.start, &mut path);
    let raw = e.message().trim_end().to_string();
    let mut key = path.join(".");
    let message = if let Some(missing) = between(&raw, "missing field `", "`") {
        let full = if key.is_empty() {
            missing.to_string()
        } else {
            format!("{key}.{missing}")
        };
        let what = keys::find(&full).map_or(String::new(), |k| format!(" ({})", k.doc()));
        let place = if key.is_empty() {
            "at the top of the file".to_string()
        } else {
            format!("in [{key}]")
        };
        let message = if keys::find(&full).is_some_and(keys::Key::is_table) {
            format!("required table [{full}] is missing; expected a [{full}] section{what}")
        } else {
            format!("required key `{missing}` is missing {place}; expected `{missing} = …`{what}")
        };
        key = full;
        message
    } else if let Some(unknown) = between(&raw, "unknown field `", "`") {
        let mut m = raw.clone();
        let allowed = allowed_names(&raw);
        if let Some(best) = closest(unknown, &allowed) {
            m.push_str(&format!(" (did you mean `{best}`?)"));
        }
        m
    } else {
        let mut m = raw
            .replace("expected f64", "expected a number")
            .replace("expected u64", "expected an integer >= 0")
            .replace("expected u32", "expected an integer in [0, 4294967295]");
        if let Some(k) = keys::find(&key) {
            m.push_str(&format!("; {key} is: {}", k.doc()));
        }
        m
    };
    locate(text, span, key, message)
}

fn between<'a>(s: &'a str, start: &str, end: &str) -> Option<&'a str> {
    let i = s.find(start)? + start.len();
    let j = s[i..].find(end)? + i;
    Some(&s[i..j])
}

fn allowed_names(msg: &str) -> Vec<String> {
    let Some(i) = msg.find("expected") else {
        return Vec::new();
    };
    msg[i..]
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

fn closest(word: &str, candidates: &[String]) -> Option<String> {
    candidates
        .iter()
        .map(|c| (distance(word, c), c))
        .filter(|(d, c)| *d <= 2.max(c.len() / 4))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c.clone())
}

/// The first `n` characters of `s` (all of it when shorter).
fn prefix(s: &str, n: usize) -> &str {
    s.char_indices().nth(n).map_or(s, |(i, _)| &s[..i])
}

/// Levenshtein distance in characters between the first 64 characters of
/// each, so that a long mistyped key costs at most 64 × 64 steps.
fn distance(a: &str, b: &str) -> usize {
    strsim::levenshtein(prefix(a, 64), prefix(b, 64))
}

#[cfg(test)]
mod tests {
    use super::{closest, distance};

    #[test]
    fn distance_basics() {
        assert_eq!(distance("kn", "k_n"), 1);
        assert_eq!(distance("", "abc"), 3);
        assert_eq!(distance("same", "same"), 0);
        // characters, not bytes
        assert_eq!(distance("ü", "u"), 1);
    }

    #[test]
    fn distance_looks_at_the_first_64_characters() {
        let a = format!("{}{}", "é".repeat(64), "x".repeat(30));
        let b = "é".repeat(64);
        assert_eq!(distance(&a, &b), 0);
        assert_eq!(distance(&a[..2 * 63], &b), 1);
    }

    #[test]
    fn closest_takes_the_nearest_within_reach() {
        let names: Vec<String> = ["k_n", "k_t", "gamma_n"].map(String::from).into();
        assert_eq!(closest("kn", &names).as_deref(), Some("k_n"));
        assert_eq!(closest("gama_n", &names).as_deref(), Some("gamma_n"));
        assert_eq!(closest("friction", &names), None);
    }
}
