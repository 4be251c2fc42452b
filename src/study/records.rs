//! Lossless storage of finished cases, for `merge` (shard outputs keep `results/`) and for `--cache`.
//!
//! A record is two files: `<name>.json` (identity, parameters, metrics as f64 bit patterns, labels, start and end
//! configuration), `<name>.samples` (the samples as little-endian f64, [`FIELDS`] per step) and `<name>.joints`
//! (the joint trace as little-endian f32, 3 n per step; a run without traces stores what it keeps: no joint
//! trace, and no samples of a sweep point). Bit patterns
//! keep NaN and ±∞ exact, so a merged or cached result writes byte-identical reports. Files are written to a
//! temporary name and renamed, so a killed run leaves no half-written record and concurrent runs may share a
//! cache.

use crate::methods::table::MethodTable;
use crate::run::case::{Case, CaseKey};
use crate::run::{CaseResult, Sample};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// f64 fields of a sample: its values, then a bit mask of which optional ones are present.
pub const FIELDS: usize = 26;

/// The layout of the samples file; a record of another layout reads as missing.
const LAYOUT: u32 = 5;

/// The optional fields of a sample, in the order of their mask bits.
fn optional(s: &Sample) -> [Option<f64>; 5] {
    [s.h2, s.hd2, s.x2, s.curvature, s.tank]
}

fn to_row(s: &Sample) -> [f64; FIELDS] {
    [
        s.t,
        s.clock,
        s.segment as f64,
        if s.moving { 1.0 } else { 0.0 },
        s.sigma,
        s.alpha,
        s.h,
        s.hd,
        s.hdot,
        s.path_dev,
        s.orient_dev,
        s.track_err,
        s.lag,
        s.tau_frac,
        s.qmargin,
        s.h2.unwrap_or(0.0),
        s.hd2.unwrap_or(0.0),
        s.x2.unwrap_or(0.0),
        s.curvature.unwrap_or(0.0),
        s.ref_speed,
        s.tank.unwrap_or(0.0),
        s.ee[0],
        s.ee[1],
        s.ee[2],
        s.qd_frac,
        optional(s)
            .iter()
            .enumerate()
            .map(|(i, v)| if v.is_some() { 1u32 << i } else { 0 })
            .sum::<u32>() as f64,
    ]
}

fn from_row(r: &[f64]) -> Sample {
    let mask = r[25] as u32;
    let present = |bit: u32, v: f64| (mask & (1 << bit) != 0).then_some(v);
    Sample {
        t: r[0],
        clock: r[1],
        segment: r[2] as usize,
        moving: r[3] != 0.0,
        sigma: r[4],
        alpha: r[5],
        h: r[6],
        hd: r[7],
        hdot: r[8],
        path_dev: r[9],
        orient_dev: r[10],
        track_err: r[11],
        lag: r[12],
        tau_frac: r[13],
        qmargin: r[14],
        h2: present(0, r[15]),
        hd2: present(1, r[16]),
        x2: present(2, r[17]),
        curvature: present(3, r[18]),
        ref_speed: r[19],
        tank: present(4, r[20]),
        ee: [r[21], r[22], r[23]],
        qd_frac: r[24],
    }
}

#[derive(Serialize, Deserialize)]
struct Header {
    version: String,
    #[serde(default)]
    layout: u32,
    id: String,
    experiment: String,
    method: String,
    #[serde(default)]
    variant: Option<String>,
    scenario: Option<usize>,
    sweep: Vec<(String, u64)>,
    params: serde_json::Value,
    metrics: BTreeMap<String, u64>,
    segment_labels: Vec<String>,
    q_start: Vec<u64>,
    q_end: Vec<u64>,
    step_cost_us: [f64; 2],
    #[serde(default)]
    wall_seconds: f64,
    samples: usize,
    /// written by a run without traces (`--no-traces`): no joint trace, and a sweep point has no samples;
    /// such a record serves only runs without traces
    #[serde(default, skip_serializing_if = "is_false")]
    trimmed: bool,
    /// an oracle case's knots and convergence (bit patterns), absent for every other method
    #[serde(default, skip_serializing_if = "Option::is_none")]
    oracle: Option<OracleBits>,
}

/// [`crate::run::result::OracleRecord`] as bit patterns.
#[derive(Serialize, Deserialize)]
struct OracleBits {
    #[serde(default)]
    knots_delta: Vec<u64>,
    #[serde(default)]
    shift: u64,
    #[serde(default)]
    segment_offsets: Vec<u64>,
    knot_times: Vec<u64>,
    history: Vec<u64>,
    #[serde(default)]
    searches: Vec<usize>,
    #[serde(default)]
    levels: Vec<(usize, usize, u64)>,
    /// (budget, rounds) of each level, beside `levels` (records written before them have none)
    #[serde(default)]
    level_budgets: Vec<(usize, usize)>,
    #[serde(default)]
    start_bests: Vec<u64>,
    #[serde(default)]
    search_seconds: f64,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn unbits(v: &[u64]) -> Vec<f64> {
    v.iter().map(|x| f64::from_bits(*x)).collect()
}

fn atomic_write(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension(format!(
        "tmp-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}

/// Write the record of `r` as `<dir>/<name>.json` + `.samples` (+ `.joints` unless `trimmed`: `r` is what a
/// run without traces keeps, see `Header::trimmed`).
pub fn write(dir: &Path, name: &str, r: &CaseResult, trimmed: bool) -> Result<(), String> {
    let io = |e: std::io::Error| format!("{}: {e}", dir.display());
    std::fs::create_dir_all(dir).map_err(io)?;
    let mut raw = Vec::with_capacity(r.samples.len() * FIELDS * 8);
    for s in &r.samples {
        for x in to_row(s) {
            raw.extend_from_slice(&x.to_le_bytes());
        }
    }
    atomic_write(&dir.join(format!("{name}.samples")), &raw).map_err(io)?;
    if !trimmed {
        let joints: Vec<u8> = r.joint_trace.iter().flat_map(|x| x.to_le_bytes()).collect();
        atomic_write(&dir.join(format!("{name}.joints")), &joints).map_err(io)?;
    }
    let header = Header {
        version: env!("CARGO_PKG_VERSION").into(),
        layout: LAYOUT,
        id: r.id.clone(),
        experiment: r.key.experiment.clone(),
        method: r.key.method.clone(),
        variant: r.key.variant.clone(),
        scenario: r.key.scenario,
        sweep: r
            .key
            .sweep
            .iter()
            .map(|(k, v)| (k.clone(), v.to_bits()))
            .collect(),
        params: r.params.clone(),
        metrics: r
            .metrics
            .iter()
            .map(|(k, v)| (k.clone(), v.to_bits()))
            .collect(),
        segment_labels: r.segment_labels.clone(),
        q_start: bits(&r.q_start),
        q_end: bits(&r.q_end),
        step_cost_us: r.step_cost_us,
        wall_seconds: r.wall_seconds,
        samples: r.samples.len(),
        trimmed,
        oracle: r.oracle.as_ref().map(|o| OracleBits {
            knots_delta: bits(&o.knots_delta),
            shift: o.shift.to_bits(),
            segment_offsets: bits(&o.segment_offsets),
            start_bests: bits(&o.start_bests),
            levels: o
                .levels
                .iter()
                .map(|l| (l.knots_per_segment, l.evaluations, l.best_value.to_bits()))
                .collect(),
            level_budgets: o.levels.iter().map(|l| (l.budget, l.rounds)).collect(),
            knot_times: bits(&o.knot_times),
            history: bits(&o.history),
            searches: o.searches.clone(),
            search_seconds: o.search_seconds,
        }),
    };
    let json = serde_json::to_vec(&header).map_err(|e| e.to_string())?;
    // the header last: a record counts only once both files are complete
    atomic_write(&dir.join(format!("{name}.json")), &json).map_err(io)
}

/// Read the record `<dir>/<name>`; None if it does not exist (or is incomplete), or if it is trimmed and
/// `with_traces` asks for the joint trace and every sample.
pub fn read(
    dir: &Path,
    name: &str,
    table: &MethodTable,
    with_traces: bool,
) -> Result<Option<CaseResult>, String> {
    let head = dir.join(format!("{name}.json"));
    let Ok(text) = std::fs::read(&head) else {
        return Ok(None);
    };
    let h: Header = serde_json::from_slice(&text)
        .map_err(|e| format!("{}: not a tsbench record: {e}", head.display()))?;
    if h.layout != LAYOUT || (h.trimmed && with_traces) {
        return Ok(None);
    }
    let raw = std::fs::read(dir.join(format!("{name}.samples")))
        .map_err(|e| format!("{}: {e}", head.display()))?;
    if raw.len() != h.samples * FIELDS * 8 {
        return Err(format!(
            "{}: samples file has the wrong length",
            head.display()
        ));
    }
    let values: Vec<f64> = raw
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect();
    let joints = match h.trimmed {
        true => Vec::new(),
        false => std::fs::read(dir.join(format!("{name}.joints")))
            .map_err(|e| format!("{}: {e}", head.display()))?,
    };
    if !h.trimmed && joints.len() != h.samples * 3 * h.q_start.len() * 4 {
        return Err(format!(
            "{}: joints file has the wrong length",
            head.display()
        ));
    }
    let joint_trace: Vec<f32> = joints
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
        .collect();
    let method = *table
        .get(&h.method)
        .ok_or_else(|| format!("{}: unknown method `{}`", head.display(), h.method))?;
    Ok(Some(CaseResult {
        id: h.id,
        key: CaseKey {
            experiment: h.experiment,
            method: h.method,
            variant: h.variant,
            scenario: h.scenario,
            sweep: h
                .sweep
                .into_iter()
                .map(|(k, v)| (k, f64::from_bits(v)))
                .collect(),
        },
        method,
        params: h.params,
        samples: values.chunks_exact(FIELDS).map(from_row).collect(),
        joint_trace,
        metrics: h
            .metrics
            .into_iter()
            .map(|(k, v)| (k, f64::from_bits(v)))
            .collect(),
        segment_labels: h.segment_labels,
        q_start: unbits(&h.q_start),
        q_end: unbits(&h.q_end),
        step_cost_us: h.step_cost_us,
        wall_seconds: h.wall_seconds,
        energy: None,
        oracle: h.oracle.map(|o| crate::run::result::OracleRecord {
            knots_delta: unbits(&o.knots_delta),
            shift: f64::from_bits(o.shift),
            segment_offsets: unbits(&o.segment_offsets),
            start_bests: unbits(&o.start_bests),
            levels: o
                .levels
                .iter()
                .enumerate()
                .map(|(i, &(k, e, b))| {
                    let (budget, rounds) = o.level_budgets.get(i).copied().unwrap_or((e, 0));
                    crate::run::result::OracleLevel {
                        knots_per_segment: k,
                        evaluations: e,
                        budget,
                        rounds,
                        best_value: f64::from_bits(b),
                    }
                })
                .collect(),
            knot_times: unbits(&o.knot_times),
            history: unbits(&o.history),
            searches: o.searches,
            search_seconds: o.search_seconds,
        }),
    }))
}

/// File name of a case's record in an output directory.
pub fn file_name(id: &str) -> String {
    id.replace('/', "__")
}

/// Cache key of a case: FNV-1a (64 bit) over the tsbench version, the case id, every resolved setting, the
/// method's parameters and the experiment's parameter tables (which a matched constant's reference reads).
pub fn cache_key(case: &Case) -> String {
    let text = format!(
        "{}\n{}\n{:?}\n{}\n{}",
        env!("CARGO_PKG_VERSION"),
        case.id(),
        case.settings,
        case.params,
        case.fingerprint
    );
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}
