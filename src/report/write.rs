//! Writing results: `metrics.json` (sorted keys, fixed formatting) and per-case CSV traces, through a temporary
//! directory renamed into place so that a failed run never leaves a half-written report.

use crate::run::CaseResult;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// `{case_id: {metric: value}}` with sorted keys and values in `{:.9e}`-free fixed formatting (shortest
/// round-trip representation, NaN as null).
pub fn metrics_json(cases: &[CaseResult]) -> String {
    let mut map: BTreeMap<&str, &BTreeMap<String, f64>> = BTreeMap::new();
    for c in cases {
        map.insert(&c.id, &c.metrics);
    }
    let mut s = String::from("{\n");
    for (i, (id, m)) in map.iter().enumerate() {
        s.push_str(&format!("  {}: {{\n", serde_json::to_string(id).unwrap()));
        for (j, (k, v)) in m.iter().enumerate() {
            let val = if v.is_finite() {
                format!("{v:?}")
            } else {
                "null".into()
            };
            s.push_str(&format!(
                "    {}: {}{}\n",
                serde_json::to_string(k).unwrap(),
                val,
                if j + 1 < m.len() { "," } else { "" }
            ));
        }
        s.push_str(&format!(
            "  }}{}\n",
            if i + 1 < map.len() { "," } else { "" }
        ));
    }
    s.push_str("}\n");
    s
}

fn trace_csv(c: &CaseResult) -> String {
    let mut s = String::from(
        "t,clock,segment,moving,sigma,alpha,h,hd,hdot,path_dev,orient_dev,track_err,h2,hd2\n",
    );
    for x in &c.samples {
        s.push_str(&format!(
            "{:.4},{:.6},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.3e},{:.3e},{:.3e},{:.6e},{:.6e}\n",
            x.t,
            x.clock,
            x.segment + 1,
            x.moving as u8,
            x.sigma,
            x.alpha,
            x.h,
            x.hd,
            x.hdot,
            x.path_dev,
            x.orient_dev,
            x.track_err,
            x.h2,
            x.hd2
        ));
    }
    s
}

/// Write `metrics.json`, `traces/<case>.csv` and whatever `extra` puts into the directory it is given, into
/// `out`: everything is first written to a temporary sibling directory and only then moved into place, so a
/// failure leaves `out` as it was. Files in `out` that this run does not produce are kept.
pub fn write_run(
    out: &Path,
    cases: &[CaseResult],
    extra: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    let io = |e: std::io::Error| format!("{}: {e}", out.display());
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(io)?;
    let tmp = parent.join(format!(
        ".tmp-{}-{}",
        out.file_name().and_then(|s| s.to_str()).unwrap_or("out"),
        std::process::id()
    ));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(io)?;
    }
    let staged = (|| -> Result<(), String> {
        std::fs::create_dir_all(tmp.join("traces")).map_err(io)?;
        std::fs::File::create(tmp.join("metrics.json"))
            .and_then(|mut f| f.write_all(metrics_json(cases).as_bytes()))
            .map_err(io)?;
        for c in cases {
            let name = c.id.replace('/', "__");
            std::fs::File::create(tmp.join("traces").join(format!("{name}.csv")))
                .and_then(|mut f| f.write_all(trace_csv(c).as_bytes()))
                .map_err(io)?;
        }
        extra(&tmp)
    })();
    if let Err(e) = staged {
        let _ = std::fs::remove_dir_all(&tmp);
        return Err(e);
    }
    std::fs::create_dir_all(out).map_err(io)?;
    for entry in std::fs::read_dir(&tmp).map_err(io)? {
        let entry = entry.map_err(io)?;
        let dest = out.join(entry.file_name());
        if dest.is_dir() {
            std::fs::remove_dir_all(&dest).map_err(io)?;
        }
        std::fs::rename(entry.path(), &dest).map_err(io)?;
    }
    std::fs::remove_dir_all(&tmp).map_err(io)?;
    Ok(())
}
