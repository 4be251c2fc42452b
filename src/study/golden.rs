//! Golden metrics: read `metrics.json`, compare a fresh run with it, print the violations.

use crate::run::CaseResult;
use crate::study::experiment::Tolerance;
use std::collections::BTreeMap;
use std::path::Path;

/// One metric outside its tolerance (or a case/metric present on one side only).
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    pub case: String,
    pub metric: String,
    pub old: Option<f64>,
    pub new: Option<f64>,
}

/// Read a golden `metrics.json`; `null` values are NaN.
pub fn read_golden(path: &Path) -> Result<BTreeMap<String, BTreeMap<String, f64>>, String> {
    let text = crate::files::read_bounded(path, 1 << 28, "a metrics file")
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let raw: UniqueMap<UniqueMap<Option<f64>>> = serde_json::from_str(&text).map_err(|e| {
        format!(
            "{}: not a metrics file ({{case: {{metric: number}}}}): line {}, column {}: {e}",
            path.display(),
            e.line(),
            e.column()
        )
    })?;
    Ok(raw
        .0
        .into_iter()
        .map(|(c, m)| {
            (
                c,
                m.0.into_iter()
                    .map(|(k, v)| (k, v.unwrap_or(f64::NAN)))
                    .collect(),
            )
        })
        .collect())
}

/// A JSON object whose keys must be unique (serde's maps keep the last of two equal keys silently).
struct UniqueMap<V>(BTreeMap<String, V>);

impl<'de, V: serde::Deserialize<'de>> serde::Deserialize<'de> for UniqueMap<V> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit<V>(std::marker::PhantomData<V>);
        impl<'de, V: serde::Deserialize<'de>> serde::de::Visitor<'de> for Visit<V> {
            type Value = UniqueMap<V>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object with unique keys")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<Self::Value, A::Error> {
                let mut out = BTreeMap::new();
                while let Some((k, v)) = a.next_entry::<String, V>()? {
                    if out.contains_key(&k) {
                        return Err(serde::de::Error::custom(format!(
                            "key `{k}` appears twice: allowed: each case and metric once"
                        )));
                    }
                    out.insert(k, v);
                }
                Ok(UniqueMap(out))
            }
        }
        d.deserialize_map(Visit(std::marker::PhantomData))
    }
}

/// Compare fresh results with the golden metrics: |new − old| ≤ atol + rtol·|old| per metric (tolerances from
/// the experiment files), NaN equals NaN, missing or extra cases and metrics are violations.
pub fn compare(
    golden: &BTreeMap<String, BTreeMap<String, f64>>,
    cases: &[CaseResult],
    tolerance: impl Fn(&str, &str) -> Tolerance,
) -> Vec<Violation> {
    let mut out = Vec::new();
    let fresh: BTreeMap<&str, &BTreeMap<String, f64>> =
        cases.iter().map(|c| (c.id.as_str(), &c.metrics)).collect();
    let ids: std::collections::BTreeSet<&str> = golden
        .keys()
        .map(|s| s.as_str())
        .chain(fresh.keys().copied())
        .collect();
    for id in ids {
        match (golden.get(id), fresh.get(id)) {
            (Some(old), Some(new)) => {
                let keys: std::collections::BTreeSet<&String> =
                    old.keys().chain(new.keys()).collect();
                for k in keys {
                    let (o, n) = (old.get(k).copied(), new.get(k).copied());
                    let ok = match (o, n) {
                        (Some(o), Some(n)) if o.is_nan() && n.is_nan() => true,
                        (Some(o), Some(n)) => {
                            let t = tolerance(id, k);
                            (n - o).abs() <= t.atol + t.rtol * o.abs()
                        }
                        _ => false,
                    };
                    if !ok {
                        out.push(Violation {
                            case: id.into(),
                            metric: k.clone(),
                            old: o,
                            new: n,
                        });
                    }
                }
            }
            (Some(_), None) => out.push(Violation {
                case: id.into(),
                metric: "(case missing from the fresh run)".into(),
                old: None,
                new: None,
            }),
            (None, Some(_)) => out.push(Violation {
                case: id.into(),
                metric: "(case not in the golden file)".into(),
                old: None,
                new: None,
            }),
            (None, None) => {}
        }
    }
    out
}

/// The violation table printed by `tsbench check`.
pub fn violation_table(v: &[Violation]) -> String {
    let f = |x: Option<f64>| x.map(|x| format!("{x:.6e}")).unwrap_or_else(|| "–".into());
    let mut s = format!(
        "{:<55} {:<28} {:>14} {:>14} {:>12}\n",
        "case", "metric", "old", "new", "diff"
    );
    for x in v {
        let diff = match (x.old, x.new) {
            (Some(o), Some(n)) => format!("{:.3e}", n - o),
            _ => "–".into(),
        };
        s.push_str(&format!(
            "{:<55} {:<28} {:>14} {:>14} {:>12}\n",
            x.case,
            x.metric,
            f(x.old),
            f(x.new),
            diff
        ));
    }
    s
}
