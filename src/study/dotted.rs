//! Dotted keys (`a.b.c`) into a raw TOML table, as `--set`, sweeps and the design use them, and the line and
//! column of a byte offset for error messages.

/// The line and column (both from 1, columns in characters) of byte `offset` in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rsplit('\n')
        .next()
        .map(|l| l.chars().count())
        .unwrap_or(0)
        + 1;
    (line, col)
}

/// The value at `dotted` in `table`, if the table sets it.
pub fn value_at<'a>(table: &'a toml::Table, dotted: &str) -> Option<&'a toml::Value> {
    let mut parts: Vec<&str> = dotted.split('.').collect();
    let last = parts.pop()?;
    let mut t = table;
    for p in parts {
        t = t.get(p)?.as_table()?;
    }
    t.get(last)
}

/// The number at `dotted` in `table`, if there is one.
pub fn get_dotted(table: &toml::Table, dotted: &str) -> Option<f64> {
    match value_at(table, dotted)? {
        toml::Value::Float(v) => Some(*v),
        toml::Value::Integer(v) => Some(*v as f64),
        _ => None,
    }
}

/// Set `a.b.c = value` in a TOML table; the key must already exist with a numeric value.
pub fn set_dotted(table: &mut toml::Table, dotted: &str, value: f64) -> Result<(), String> {
    let mut parts: Vec<&str> = dotted.split('.').collect();
    let last = parts.pop().ok_or("empty key")?;
    let mut t = table;
    for p in parts {
        t = t
            .get_mut(p)
            .and_then(|v| v.as_table_mut())
            .ok_or_else(|| format!("no table `{p}` in the file"))?;
    }
    match t.get(last) {
        Some(toml::Value::Float(_)) | Some(toml::Value::Integer(_)) => {
            t.insert(last.to_string(), toml::Value::Float(value));
            Ok(())
        }
        Some(_) => Err(format!("`{last}` is not a number")),
        None => Err(format!(
            "no key `{last}` in the file (a swept key must be set in the file)"
        )),
    }
}
