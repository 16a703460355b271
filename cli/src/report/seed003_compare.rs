//! The AHPF-against-CHPF table of the seed-003 section: per scenario (free, flat, curved) the
//! tip position error RMS, the internal-force error RMS and the contact-force error RMS of each
//! scheme (last 5 s), and CHPF/AHPF of the internal-force error (the paper's claim: ≥ 5×).
//! The recording reported on gives one cell; each `tandem report --compare FILE` another.

use super::seed003::{section_of, Seed003Report};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One scheme's figures in one scenario.
#[derive(Debug, Clone, Serialize, Default)]
pub struct SchemeFigures {
    /// The recording they come from (for the one reported on: its deployment name).
    pub file: String,
    pub tip_rms_mm: Option<f64>,
    pub internal_force_rms_n: Option<f64>,
    pub contact_force_rms_n: Option<f64>,
}

/// One scenario's row.
#[derive(Debug, Clone, Serialize, Default)]
pub struct ComparisonRow {
    pub scenario: String,
    pub ahpf: Option<SchemeFigures>,
    pub chpf: Option<SchemeFigures>,
    /// CHPF's internal-force error RMS over AHPF's.
    pub internal_force_ratio: Option<f64>,
}

const SCENARIOS: [&str; 3] = ["free", "flat", "curved"];
/// A cell without a run.
const EMPTY_CELL: &str = "       -        -        -";

fn figures(r: &Seed003Report, file: &str) -> SchemeFigures {
    SchemeFigures {
        file: file.into(),
        tip_rms_mm: r.tip_rms_mm,
        internal_force_rms_n: r.internal_force_rms_n,
        contact_force_rms_n: r.contact_force_rms_n,
    }
}

/// The seed-003 figures of another recording (its plots go into `out_dir`).
fn other(file: &Path, out_dir: &Path) -> Result<Seed003Report, String> {
    let what = |e: String| format!("--compare {}: {e}", file.display());
    let bytes = tandem_recorder::read::read_file(file).map_err(what)?;
    let contents = tandem_recorder::read::scan(&bytes, |_| false, |_, _| {})
        .map_err(|e| what(e.to_string()))?;
    let (dep, _) = super::deployment(&contents).map_err(|e| what(e.to_string()))?;
    section_of(&bytes, &dep, out_dir)?.ok_or_else(|| what("no dual-arm plant".into()))
}

/// The table over `this` (the recording reported on, `file`) and the `compare` recordings;
/// a recording whose scenario and scheme already have a cell is noted and skipped.
pub fn table(
    this: &Seed003Report,
    file: &str,
    compare: &[PathBuf],
    out_dir: &Path,
    notes: &mut Vec<String>,
) -> Vec<ComparisonRow> {
    let mut runs = vec![(this.clone(), file.to_owned())];
    for (k, f) in compare.iter().enumerate() {
        match other(f, &out_dir.join(format!("compare-{}", k + 1))) {
            Ok(r) => runs.push((r, f.display().to_string())),
            Err(e) => notes.push(e),
        }
    }
    let mut rows: Vec<ComparisonRow> = SCENARIOS
        .iter()
        .map(|s| ComparisonRow {
            scenario: (*s).into(),
            ..Default::default()
        })
        .collect();
    for (r, f) in &runs {
        let Some(row) = rows.iter_mut().find(|row| row.scenario == r.surface) else {
            notes.push(format!(
                "{f}: surface {:?} is not a Sec. 5 scenario",
                r.surface
            ));
            continue;
        };
        let cell = match r.controller.as_str() {
            "chpf" => &mut row.chpf,
            _ => &mut row.ahpf,
        };
        if cell.is_some() {
            notes.push(format!(
                "{f}: a second {} {} run, not tabulated",
                r.controller, r.surface
            ));
            continue;
        }
        *cell = Some(figures(r, f));
    }
    for row in &mut rows {
        let li = |c: &Option<SchemeFigures>| c.as_ref().and_then(|c| c.internal_force_rms_n);
        row.internal_force_ratio = match (li(&row.ahpf), li(&row.chpf)) {
            (Some(a), Some(c)) if a > 0.0 => Some(c / a),
            _ => None,
        };
    }
    rows.retain(|r| r.ahpf.is_some() || r.chpf.is_some());
    rows
}

/// The table as text.
pub fn render(rows: &[ComparisonRow]) -> String {
    let f = |v: Option<f64>, p: usize| v.map_or("-".into(), |x| format!("{x:.p$}"));
    let cell = |c: &Option<SchemeFigures>| match c {
        Some(c) => format!(
            "{:>8} {:>8} {:>8}",
            f(c.tip_rms_mm, 3),
            f(c.internal_force_rms_n, 3),
            f(c.contact_force_rms_n, 3)
        ),
        None => EMPTY_CELL.to_string(),
    };
    let mut s = String::from(
        "AHPF against CHPF (RMS over the last 5 s; tip mm, internal-force error N, contact-force error N)\n\
         scenario |     AHPF tip   λ_I err  λ_t err |     CHPF tip   λ_I err  λ_t err | CHPF/AHPF λ_I\n",
    );
    for r in rows {
        s += &format!(
            "{:<8} | {} | {} | {}\n",
            r.scenario,
            cell(&r.ahpf),
            cell(&r.chpf),
            f(r.internal_force_ratio, 1)
        );
    }
    s
}
