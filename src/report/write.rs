//! Writing results: `metrics.json` (sorted keys, fixed formatting) and per-case CSV traces, through a temporary
//! directory renamed into place so that a failed run never leaves a half-written report.

use crate::run::CaseResult;
use rayon::prelude::*;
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
    use std::fmt::Write as _;
    let header =
        "t,clock,segment,moving,sigma,alpha,h,hd,hdot,path_dev,orient_dev,track_err,h2,hd2,curvature,tank\n";
    let mut s = String::with_capacity(header.len() + 160 * c.samples.len());
    s.push_str(header);
    // an empty cell: the column does not apply to this case or step
    let opt = |v: Option<f64>| v.map(|x| format!("{x:.6e}")).unwrap_or_default();
    for x in &c.samples {
        // writing into a String cannot fail
        let _ = writeln!(
            s,
            "{:.4},{:.6},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.3e},{:.3e},{:.3e},{},{},{},{}",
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
            opt(x.h2),
            opt(x.hd2),
            opt(x.curvature),
            opt(x.tank)
        );
    }
    s
}

/// An advisory lock on an output directory (or, while it does not exist yet, on its nearest existing ancestor),
/// held by a run from before its first simulation until its output is in place.
pub struct OutputLock {
    _file: std::fs::File,
}

/// Check that `out` can become the output directory and lock it: it is a directory or does not exist, its
/// nearest existing ancestor is a writable directory, and no other tsbench run holds the lock. Nothing is left
/// behind by the check.
pub fn claim_output(out: &Path) -> Result<OutputLock, String> {
    let shown = out.display();
    if out.exists() && !out.is_dir() {
        return Err(format!(
            "--out {shown}: exists and is not a directory: allowed: a directory or a path that does not exist"
        ));
    }
    let mut ancestor = out;
    while !ancestor.exists() {
        ancestor = match ancestor.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
    }
    if !ancestor.is_dir() {
        return Err(format!(
            "--out {shown}: `{}` is not a directory",
            ancestor.display()
        ));
    }
    let probe = ancestor.join(format!(".tsbench-probe-{}", std::process::id()));
    std::fs::create_dir(&probe)
        .and_then(|_| std::fs::remove_dir(&probe))
        .map_err(|e| {
            format!(
                "--out {shown}: `{}` is not writable: {e}",
                ancestor.display()
            )
        })?;
    let target = if out.is_dir() { out } else { ancestor };
    let file = std::fs::File::open(target)
        .map_err(|e| format!("--out {shown}: cannot open `{}`: {e}", target.display()))?;
    match file.try_lock() {
        Ok(()) => Ok(OutputLock { _file: file }),
        Err(std::fs::TryLockError::WouldBlock) => Err(format!(
            "--out {shown}: another tsbench run is writing there (lock on `{}`); wait for it to finish",
            target.display()
        )),
        Err(std::fs::TryLockError::Error(e)) => {
            Err(format!("--out {shown}: cannot lock `{}`: {e}", target.display()))
        }
    }
}

/// Removes a staging directory unless the run got as far as moving it into place.
struct Staging<'a> {
    dir: &'a Path,
    armed: bool,
}

impl Drop for Staging<'_> {
    fn drop(&mut self) {
        if self.armed {
            let _ = std::fs::remove_dir_all(self.dir);
        }
    }
}

fn copy_recursive(from: &Path, to: &Path) -> std::io::Result<()> {
    if from.is_dir() {
        std::fs::create_dir_all(to)?;
        for e in std::fs::read_dir(from)? {
            let e = e?;
            copy_recursive(&e.path(), &to.join(e.file_name()))?;
        }
        Ok(())
    } else {
        std::fs::copy(from, to).map(|_| ())
    }
}

/// Write `metrics.json`, `traces/<case>.csv` and whatever `extra` puts into the directory it is given, into
/// `out`. Everything is staged in a sibling directory (with the files of `out` this run does not produce copied
/// over), and the staged directory replaces `out` in one rename; the previous `out` is kept until that rename
/// succeeded and restored if it fails. A failure at any point leaves `out` complete and removes the staging.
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
    let name = out.file_name().and_then(|s| s.to_str()).unwrap_or("out");
    let pid = std::process::id();
    let tmp = parent.join(format!(".tmp-{name}-{pid}"));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(io)?;
    }
    let mut staging = Staging {
        dir: &tmp,
        armed: true,
    };
    std::fs::create_dir_all(tmp.join("traces")).map_err(io)?;
    std::fs::File::create(tmp.join("metrics.json"))
        .and_then(|mut f| f.write_all(metrics_json(cases).as_bytes()))
        .map_err(io)?;
    // traces in parallel (each file is independent; the first error in case order is reported)
    let written: Vec<std::io::Result<()>> = cases
        .par_iter()
        .map(|c| {
            let file = c.id.replace('/', "__");
            std::fs::File::create(tmp.join("traces").join(format!("{file}.csv")))
                .and_then(|mut f| f.write_all(trace_csv(c).as_bytes()))
        })
        .collect();
    written
        .into_iter()
        .collect::<std::io::Result<()>>()
        .map_err(io)?;
    extra(&tmp)?;
    if out.is_dir() {
        for entry in std::fs::read_dir(out).map_err(io)? {
            let entry = entry.map_err(io)?;
            let staged = tmp.join(entry.file_name());
            if !staged.exists() {
                copy_recursive(&entry.path(), &staged).map_err(io)?;
            }
        }
        let old = parent.join(format!(".old-{name}-{pid}"));
        std::fs::rename(out, &old).map_err(io)?;
        if let Err(e) = std::fs::rename(&tmp, out) {
            let _ = std::fs::rename(&old, out);
            return Err(io(e));
        }
        staging.armed = false;
        std::fs::remove_dir_all(&old).map_err(io)?;
    } else {
        std::fs::rename(&tmp, out).map_err(io)?;
        staging.armed = false;
    }
    Ok(())
}
