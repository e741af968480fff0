//! Traces as one JSON object: `columns` (name → array, `t` included),
//! `order` (the column order, since a JSON object has none) and `units`
//! (name → units), with the run's title.

use anacomp_run::Recording;

pub(crate) fn json_bytes(rec: &Recording) -> Vec<u8> {
    let mut cols = serde_json::Map::new();
    let mut unit = serde_json::Map::new();
    cols.insert("t".into(), serde_json::json!(rec.time));
    unit.insert("t".into(), serde_json::json!("s"));
    for c in &rec.columns {
        cols.insert(c.label.clone(), serde_json::json!(c.values));
        unit.insert(c.label.clone(), serde_json::json!(c.units));
    }
    let order: Vec<&str> = std::iter::once("t")
        .chain(rec.columns.iter().map(|c| c.label.as_str()))
        .collect();
    let value = serde_json::json!({
        "title": rec.title,
        "order": order,
        "units": unit,
        "columns": cols,
    });
    // A `Value` of strings and finite-or-null numbers always serialises.
    let mut v = value.to_string().into_bytes();
    v.push(b'\n');
    v
}
