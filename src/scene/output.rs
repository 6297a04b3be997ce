//! What a run writes and when: the validated output settings and the names of the snapshots.

use crate::error::SpecError;

/// Output settings (validated).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct OutputConfig {
    /// Snapshot times (s), increasing, in (0, end] (0 writes the initial state).
    pub times: Vec<f64>,
    /// Fractional digits of the snapshot names (`t0000043200s` with 0, `t0000043200.2s` with 1),
    /// chosen once per run from `times`: 0 when every time is a whole number of seconds, else the
    /// fewest (at most [`MAX_TAG_DECIMALS`]) that write every time exactly.
    pub tag_decimals: usize,
    pub csv: bool,
    pub vtk: bool,
    pub figures: bool,
    /// Gridded fields per snapshot (`fields_t...s.csv`, with `vtk` also `.vti`).
    pub fields: bool,
    /// `fields.nc` and `particles.nc`.
    pub netcdf: bool,
    /// Steps between in-memory checkpoints (the state written if a later step fails).
    pub checkpoint_every: u64,
}

/// Most fractional digits (1 ns) of a snapshot name.
pub const MAX_TAG_DECIMALS: usize = 9;

/// The name tag of a snapshot at time `t` (s) with `decimals` fractional digits: ten integer
/// digits, zero-padded (`t0000043200s`, `t0000000000.001s`).
pub fn snapshot_tag(t: f64, decimals: usize) -> String {
    if decimals == 0 {
        format!("t{t:010.0}s")
    } else {
        format!("t{t:0w$.decimals$}s", w = 11 + decimals)
    }
}

/// Fractional digits of the snapshot names of a run with snapshot `times` (s, as given, finite and
/// non-negative): 0 when all are whole seconds (the names of whole-second runs never change), else
/// the fewest digits, up to [`MAX_TAG_DECIMALS`], that write every time exactly. Two different
/// times that would still share a name (closer than 1 ns) are an error naming both keys.
pub(crate) fn snapshot_tag_decimals(f: &str, times: &[f64]) -> Result<usize, SpecError> {
    let exact = |d: usize| {
        times
            .iter()
            .all(|&t| format!("{t:.d$}").parse::<f64>().ok() == Some(t))
    };
    let decimals = if times.iter().all(|t| t.fract() == 0.0) {
        0
    } else {
        (1..=MAX_TAG_DECIMALS)
            .find(|&d| exact(d))
            .unwrap_or(MAX_TAG_DECIMALS)
    };
    // (tag, index) sorted: equal tags are neighbours (O(n log n) for long lists of times)
    let mut tags: Vec<(String, usize)> = times
        .iter()
        .enumerate()
        .map(|(k, &t)| (snapshot_tag(t, decimals), k))
        .collect();
    tags.sort();
    for w in tags.windows(2) {
        let ((ta, a), (tb, b)) = (&w[0], &w[1]);
        let (i, j) = ((*a).min(*b), (*a).max(*b));
        if ta == tb && times[i] != times[j] {
            return Err(SpecError::invalid(
                f,
                format!(
                    "keys `output.times[{i}]` = {} and `output.times[{j}]` = {} give the same \
                     snapshot name {ta}: snapshot times must differ by at least 1e-{MAX_TAG_DECIMALS} s",
                    times[i], times[j]
                ),
            ));
        }
    }
    Ok(decimals)
}

/// Drops the snapshot times past the end `end` (s) (a shorter `--set time.end` against the file's
/// times) and puts `end` in their place; returns the note saying so (`file` names the scene).
pub fn clip_times(file: &str, times: &mut Vec<f64>, end: f64) -> Option<String> {
    let past: Vec<String> = times
        .iter()
        .filter(|t| t.is_finite() && **t > end)
        .map(|t| t.to_string())
        .collect();
    if past.is_empty() {
        return None;
    }
    times.retain(|t| !(t.is_finite() && *t > end));
    if !times.contains(&end) {
        times.push(end);
    }
    Some(format!(
        "{file}: `output.times` {} after `time.end` = {end} s: dropped, a snapshot at time.end written instead",
        past.join(", ")
    ))
}
