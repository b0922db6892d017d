//! docs/field-files.md and the field-file parser must list the same keys.
//!
//! The parser's keys are learnt from the parser itself: an unknown key is
//! refused with the list of keys known in that table, and probing each
//! top-level key as `[k]` / `[[k]]` tells tables and arrays of tables from
//! plain values. The documented keys are the first column of the tables in the
//! document's "Keys" section (`name`, `[lidar] rate`, `[[gap]] at`, and one
//! row per table, `[lidar]`, `[[gap]]`). Every documented default is checked
//! too: setting a key to it must parse, and it must be what the parser gives
//! when the key is left out.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

use row_sim::FieldSpec;

const BOGUS: &str = "zz_not_a_field_key";

/// How a top-level key is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Shape {
    Value,
    Table,
    ArrayOfTables,
}

/// A key as the document names it: `table` is empty at the top level.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct DocKey {
    table: String,
    shape: Shape,
    /// Empty for the row of a table itself (`[lidar]`).
    key: String,
}

impl DocKey {
    fn label(&self) -> String {
        let prefix = match self.shape {
            Shape::Value => String::new(),
            Shape::Table => format!("[{}]", self.table),
            Shape::ArrayOfTables => format!("[[{}]]", self.table),
        };
        match (prefix.is_empty(), self.key.is_empty()) {
            (true, _) => self.key.clone(),
            (false, true) => prefix,
            (false, false) => format!("{prefix} {}", self.key),
        }
    }

    /// The smallest file that has this key's table (empty at the top level).
    fn table_header(&self) -> String {
        match self.shape {
            Shape::Value => String::new(),
            Shape::Table => format!("[{}]\n", self.table),
            Shape::ArrayOfTables => format!("[[{}]]\n", self.table),
        }
    }
}

fn doc_text() -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../docs/field-files.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// The cells of the key tables in the "## Keys" section: key cell, default cell.
fn documented_rows(text: &str) -> Vec<(DocKey, String)> {
    documented_rows_in(text, "Keys")
}

/// The cells of the key tables in the `## {section}` section.
fn documented_rows_in(text: &str, section: &str) -> Vec<(DocKey, String)> {
    let mut in_keys = false;
    let mut rows = Vec::new();
    for line in text.lines() {
        if let Some(heading) = line.strip_prefix("## ") {
            in_keys = heading.trim() == section;
            continue;
        }
        if !in_keys || !line.starts_with("| `") {
            continue;
        }
        let cells: Vec<&str> = line.trim().trim_matches('|').split('|').collect();
        assert!(cells.len() >= 2, "key row without a default column: {line}");
        let key_cell = cells[0].trim();
        let name = key_cell
            .strip_prefix('`')
            .and_then(|s| s.strip_suffix('`'))
            .unwrap_or_else(|| panic!("first cell is not one `key`: {line}"));
        rows.push((parse_doc_key(name), cells[1].trim().to_string()));
    }
    rows
}

fn parse_doc_key(name: &str) -> DocKey {
    let (shape, rest) = if let Some(r) = name.strip_prefix("[[") {
        (Shape::ArrayOfTables, r.split_once("]]"))
    } else if let Some(r) = name.strip_prefix('[') {
        (Shape::Table, r.split_once(']'))
    } else {
        return DocKey {
            table: String::new(),
            shape: Shape::Value,
            key: name.to_string(),
        };
    };
    let (table, key) = rest.unwrap_or_else(|| panic!("unclosed table name in `{name}`"));
    DocKey {
        table: table.trim().to_string(),
        shape,
        key: key.trim().to_string(),
    }
}

/// The parser's keys in one table, from its unknown-key message.
fn known_keys(file_head: &str) -> BTreeSet<String> {
    let text = format!("{file_head}{BOGUS} = 1\n");
    let err = FieldSpec::from_toml_str(&text)
        .err()
        .unwrap_or_else(|| panic!("a bogus key was accepted in:\n{text}"));
    assert!(
        err.key.ends_with(BOGUS),
        "unexpected error for {text:?}: {err}"
    );
    let list = err
        .problem
        .split_once("known here: ")
        .and_then(|(_, rest)| rest.rsplit_once(')'))
        .map(|(list, _)| list)
        .unwrap_or_else(|| panic!("the unknown-key message lists no keys: {err}"));
    let keys: BTreeSet<String> = list.split(',').map(|k| k.trim().to_string()).collect();
    assert!(!keys.is_empty() && !keys.contains(""), "{err}");
    keys
}

/// Every key the parser accepts, as the document would name it.
fn parser_keys() -> BTreeSet<DocKey> {
    let mut out = BTreeSet::new();
    for top in known_keys("") {
        let as_array = FieldSpec::from_toml_str(&format!("[[{top}]]\n{BOGUS} = 1\n")).err();
        let as_table = FieldSpec::from_toml_str(&format!("[{top}]\n{BOGUS} = 1\n")).err();
        let shape = if as_array.is_some_and(|e| e.key == format!("{top}[0].{BOGUS}")) {
            Shape::ArrayOfTables
        } else if as_table.is_some_and(|e| e.key == format!("{top}.{BOGUS}")) {
            Shape::Table
        } else {
            Shape::Value
        };
        if shape == Shape::Value {
            out.insert(DocKey {
                table: String::new(),
                shape,
                key: top,
            });
            continue;
        }
        let table_row = DocKey {
            table: top.clone(),
            shape,
            key: String::new(),
        };
        for key in known_keys(&table_row.table_header()) {
            out.insert(DocKey {
                key,
                ..table_row.clone()
            });
        }
        out.insert(table_row);
    }
    out
}

/// The value at `key` of a parsed spec, written back as TOML.
fn value_in(spec: &FieldSpec, key: &DocKey) -> Option<toml::Value> {
    let text = toml::to_string(spec).expect("a spec serialises");
    let root: toml::Table = text.parse().expect("serialised spec is TOML");
    let table = match key.shape {
        Shape::Value => return root.get(&key.key).cloned(),
        Shape::Table => root.get(&key.table)?.as_table()?,
        Shape::ArrayOfTables => root.get(&key.table)?.as_array()?.first()?.as_table()?,
    };
    table.get(&key.key).cloned()
}

fn same_value(a: &toml::Value, b: &toml::Value) -> bool {
    use toml::Value as V;
    let number = |v: &V| match v {
        V::Integer(i) => Some(*i as f64),
        V::Float(f) => Some(*f),
        _ => None,
    };
    match (a, b) {
        (V::Array(x), V::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same_value(p, q))
        }
        _ => match (number(a), number(b)) {
            // Spec values are f32: compare to single precision.
            (Some(x), Some(y)) => (x - y).abs() <= 1e-6 * x.abs().max(1.0),
            _ => a == b,
        },
    }
}

#[test]
fn the_document_lists_exactly_the_keys_the_parser_accepts() {
    // The plant-map keys have no default to parse at (they name a file and
    // a place on it): they are listed in their own section.
    let text = doc_text();
    let mut rows = documented_rows(&text);
    rows.extend(documented_rows_in(&text, "Plant maps"));
    assert!(
        rows.len() > 10,
        "no key table found under `## Keys` in docs/field-files.md"
    );
    let mut documented = BTreeSet::new();
    for (key, _) in &rows {
        assert!(
            documented.insert(key.clone()),
            "`{}` is documented twice",
            key.label()
        );
    }
    let accepted = parser_keys();
    let undocumented: Vec<String> = accepted
        .difference(&documented)
        .map(DocKey::label)
        .collect();
    let unknown: Vec<String> = documented
        .difference(&accepted)
        .map(DocKey::label)
        .collect();
    assert!(
        undocumented.is_empty() && unknown.is_empty(),
        "docs/field-files.md and the parser disagree.\n  accepted but not documented: {undocumented:?}\n  documented but refused: {unknown:?}"
    );
}

#[test]
fn every_documented_key_parses_at_its_documented_default() {
    let rows = documented_rows(&doc_text());
    assert!(!rows.is_empty());
    for (key, default) in rows {
        let head = key.table_header();
        if key.key.is_empty() {
            // A table's own row: the table alone, all its keys at their defaults.
            FieldSpec::from_toml_str(&head)
                .unwrap_or_else(|e| panic!("`{}` alone is refused: {e}", key.label()));
            continue;
        }
        let literal = default
            .strip_prefix('`')
            .and_then(|s| s.strip_suffix('`'))
            .unwrap_or_else(|| {
                panic!(
                    "the default of `{}` is not one TOML value in backticks: {default}",
                    key.label()
                )
            });
        let text = format!("{head}{} = {literal}\n", key.key);
        let set = FieldSpec::from_toml_str(&text).unwrap_or_else(|e| {
            panic!(
                "`{}` at its documented default is refused: {e}",
                key.label()
            )
        });
        let left_out = FieldSpec::from_toml_str(&head).expect("the bare table parses");
        let documented: toml::Table = format!("v = {literal}").parse().expect("TOML literal");
        let documented = &documented["v"];
        let actual = value_in(&left_out, &key)
            .unwrap_or_else(|| panic!("`{}` is missing from a parsed spec", key.label()));
        assert!(
            same_value(documented, &actual),
            "`{}`: documented default {documented} but the parser's default is {actual}",
            key.label()
        );
        assert_eq!(
            set,
            left_out,
            "`{}` = its default changes the spec",
            key.label()
        );
    }
}

#[test]
fn the_example_in_the_document_parses() {
    let text = doc_text();
    let start = text
        .find("```toml\n")
        .expect("docs/field-files.md has a ```toml example");
    let body = &text[start + "```toml\n".len()..];
    let end = body.find("```").expect("the example is closed");
    let spec = FieldSpec::from_toml_str(&body[..end])
        .unwrap_or_else(|e| panic!("the example field file is refused: {e}"));
    assert!(!spec.name.is_empty());
}

#[test]
fn doc_key_names_round_trip() {
    for name in [
        "length",
        "[lidar] rate",
        "[[gap]] at",
        "[robot]",
        "[[curve]]",
    ] {
        assert_eq!(parse_doc_key(name).label(), name);
    }
    let counted: BTreeMap<Shape, usize> = parser_keys().iter().fold(BTreeMap::new(), |mut m, k| {
        *m.entry(k.shape).or_default() += 1;
        m
    });
    // The parser has plain keys, tables and arrays of tables: the probing works.
    assert_eq!(counted.len(), 3, "{counted:?}");
}
