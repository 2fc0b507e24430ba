//! The pass over a replica's `timeseries.csv`: the unwrapped φ of every row after the
//! skip, the end point's ρ and Z into block accumulators, thinned copies for the plots,
//! and which rows have the end on the axis (ρ below [`PHI_MIN_RHO`], where φ is
//! undefined).

use super::report::Notes;
use super::{input_err, PLOT_POINTS};
use anyhow::{Context, Result};
use polytube_analysis::observables::stats::BlockedStats;
use polytube_io::run_files::PHI_MIN_RHO;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::Path;

#[derive(Debug, Clone)]
pub(super) struct Thinner<T> {
    pub(super) cap: usize,
    pub(super) stride: usize,
    pub(super) seen: usize,
    pub(super) points: Vec<T>,
}

impl<T: Copy> Thinner<T> {
    pub(super) fn new(cap: usize) -> Self {
        Thinner {
            cap: cap.max(1),
            stride: 1,
            seen: 0,
            points: Vec::new(),
        }
    }

    pub(super) fn push(&mut self, x: T) {
        if self.seen.is_multiple_of(self.stride) {
            self.points.push(x);
            if self.points.len() >= 2 * self.cap {
                self.points = self.points.iter().step_by(2).copied().collect();
                self.stride *= 2;
            }
        }
        self.seen += 1;
    }
}

/// One replica's time series after the skip.
pub(super) struct Timeseries {
    pub(super) first_step: Option<u64>,
    pub(super) last_step: Option<u64>,
    pub(super) rows_total: usize,
    pub(super) phi: Vec<f64>,
    /// The total energy of the same rows, kB·T0 (NaN where the file has none; only for
    /// the equilibration check).
    pub(super) energy: Vec<f64>,
    pub(super) plot_phi: Thinner<(f64, f64)>,
    pub(super) plot_xy: Thinner<(f64, f64)>,
    /// The rows used whose ρ is below [`PHI_MIN_RHO`] (φ undefined there): how many, and
    /// the step of the last of them.
    pub(super) on_axis: (usize, Option<u64>),
    /// The index in `phi` of the first row used whose ρ is at least [`PHI_MIN_RHO`], and
    /// its step.
    pub(super) first_defined: Option<(usize, u64)>,
}

impl Timeseries {
    /// Net change of the unwrapped φ from the first row used where it is defined to the
    /// last row used.
    pub(super) fn phi_change(&self) -> Option<f64> {
        let (i, _) = self.first_defined?;
        Some(self.phi.last()? - self.phi[i])
    }
}

/// The step of the last complete row of a time series (read from the file's tail).
pub(super) fn last_recorded_step(path: &Path) -> Result<Option<u64>> {
    let mut f = std::fs::File::open(path)
        .map_err(|e| input_err(format!("cannot open `{}`: {e}", path.display())))?;
    let len = f.metadata().map(|m| m.len()).unwrap_or(0);
    let start = len.saturating_sub(65_536);
    f.seek(SeekFrom::Start(start))
        .with_context(|| format!("cannot read `{}`", path.display()))?;
    let mut tail = Vec::new();
    f.read_to_end(&mut tail)
        .with_context(|| format!("cannot read `{}`", path.display()))?;
    let text = String::from_utf8_lossy(&tail);
    Ok(text
        .split('\n')
        .rev()
        .skip(1) // the part after the last newline: empty, or a row cut short
        .find_map(|l| l.split(',').next()?.trim().parse::<u64>().ok()))
}

/// Column indices of the fields the analysis reads.
struct Columns {
    count: usize,
    step: usize,
    x: usize,
    y: usize,
    z: usize,
    phi: usize,
    total: Option<usize>,
}

fn columns(header: &str, path: &Path) -> Result<Columns> {
    let names: Vec<&str> = header.split(',').map(|s| s.trim()).collect();
    let find = |n: &str| {
        names.iter().position(|c| *c == n).ok_or_else(|| {
            input_err(format!(
                "`{}`: the header has no column `{n}` (is it a polytube time series?)",
                path.display()
            ))
        })
    };
    Ok(Columns {
        count: names.len(),
        step: find("step")?,
        x: find("X")?,
        y: find("Y")?,
        z: find("Z")?,
        phi: find("phi")?,
        total: names.iter().position(|c| *c == "total"),
    })
}

pub(super) fn read_timeseries(
    path: &Path,
    every: u64,
    dt: f64,
    skip: u64,
    rho: &mut BlockedStats,
    z: &mut BlockedStats,
    notes: &mut Notes,
) -> Result<Timeseries> {
    let shown = path.display().to_string();
    let file =
        std::fs::File::open(path).map_err(|e| input_err(format!("cannot open `{shown}`: {e}")))?;
    let mut reader = BufReader::new(file);
    let mut line = String::new();
    let mut read_line = |line: &mut String| -> Result<usize> {
        line.clear();
        reader
            .read_line(line)
            .map_err(|e| input_err(format!("cannot read `{shown}`: {e}")))
    };
    if read_line(&mut line)? == 0 {
        return Err(input_err(format!("`{shown}` is empty (no header)")));
    }
    let cols = columns(line.trim_end(), path)?;
    let mut ts = Timeseries {
        first_step: None,
        last_step: None,
        rows_total: 0,
        phi: Vec::new(),
        energy: Vec::new(),
        plot_phi: Thinner::new(PLOT_POINTS),
        plot_xy: Thinner::new(PLOT_POINTS),
        on_axis: (0, None),
        first_defined: None,
    };
    let mut prev: Option<u64> = None;
    let mut lineno = 1usize;
    loop {
        let n = read_line(&mut line)?;
        if n == 0 {
            break;
        }
        lineno += 1;
        let complete = line.ends_with('\n');
        let text = line.trim_end();
        if text.is_empty() {
            continue;
        }
        let fields: Vec<&str> = text.split(',').collect();
        let parsed = (fields.len() == cols.count)
            .then(|| {
                let f = |i: usize| {
                    fields[i]
                        .trim()
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                };
                Some((
                    fields[cols.step].trim().parse::<u64>().ok()?,
                    [f(cols.x)?, f(cols.y)?, f(cols.z)?],
                    f(cols.phi)?,
                ))
            })
            .flatten();
        let Some((step, [x, y, zz], phi)) = parsed else {
            if !complete {
                notes.warnings.push(format!(
                    "{shown}:{lineno}: the last row is cut short (a run stopped while writing it); ignored"
                ));
                break;
            }
            return Err(input_err(format!(
                "{shown}:{lineno}: expected {} comma-separated numbers (finite step, X, Y, Z, phi)",
                cols.count
            )));
        };
        if let Some(p) = prev {
            if p.checked_add(every) != Some(step) {
                return Err(input_err(format!(
                    "{shown}:{lineno}: step {step} follows step {p}, but rows must come every \
                     output.timeseries_every = {every} steps"
                )));
            }
        }
        prev = Some(step);
        ts.rows_total += 1;
        if step < skip {
            continue;
        }
        ts.first_step.get_or_insert(step);
        ts.last_step = Some(step);
        ts.phi.push(phi);
        ts.energy.push(
            cols.total
                .and_then(|i| fields.get(i)?.trim().parse::<f64>().ok())
                .unwrap_or(f64::NAN),
        );
        let r = x.hypot(y);
        if r < PHI_MIN_RHO {
            ts.on_axis = (ts.on_axis.0 + 1, Some(step));
        } else if ts.first_defined.is_none() {
            ts.first_defined = Some((ts.phi.len() - 1, step));
        }
        rho.push(r);
        z.push(zz);
        let t = step as f64 * dt;
        ts.plot_phi.push((t, phi));
        ts.plot_xy.push((x, y));
    }
    Ok(ts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinner_keeps_a_regular_subsample_of_bounded_size() {
        let mut t = Thinner::new(10);
        for i in 0..1000usize {
            t.push(i);
        }
        assert!(
            t.points.len() < 20 && t.points.len() >= 10,
            "{}",
            t.points.len()
        );
        let stride = t.stride;
        assert!(t.points.iter().enumerate().all(|(k, &v)| v == k * stride));
    }

    #[test]
    fn last_step_comes_from_the_last_complete_row() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("ts.csv");
        std::fs::write(&p, "step,phi\n0,0.1\n10,0.2\n20,0.").unwrap();
        assert_eq!(last_recorded_step(&p).unwrap(), Some(10));
        std::fs::write(&p, "step,phi\n").unwrap();
        assert_eq!(last_recorded_step(&p).unwrap(), None);
    }

    #[test]
    fn rows_with_the_end_on_the_axis_are_counted_and_phi_change_skips_them() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("ts.csv");
        // Steps 0 and 10 on the axis (φ of rounding noise), then off it, then on it again.
        std::fs::write(
            &p,
            "step,X,Y,Z,phi,rho\n0,-2e-16,0,40,3.14159,2e-16\n10,1e-16,1e-16,40,6.9,1.4e-16\n\
             20,0.1,0,40,6.25,0.1\n30,0,0.2,40,7.85,0.2\n40,0,1e-17,40,7.85,1e-17\n",
        )
        .unwrap();
        let new = || BlockedStats::new(1).unwrap();
        let (mut rho, mut z, mut notes) = (new(), new(), Notes::default());
        let ts = read_timeseries(&p, 10, 0.001, 0, &mut rho, &mut z, &mut notes).unwrap();
        assert_eq!(ts.on_axis, (3, Some(40)));
        assert_eq!(ts.first_defined, Some((2, 20)));
        assert_eq!(ts.phi_change(), Some(7.85 - 6.25));
        // After a skip past the first defined row the next one starts.
        let ts = read_timeseries(&p, 10, 0.001, 30, &mut rho, &mut z, &mut notes).unwrap();
        assert_eq!(
            (ts.on_axis, ts.first_defined),
            ((1, Some(40)), Some((0, 30)))
        );
        assert_eq!(ts.phi_change(), Some(0.0));
        // Never off the axis: no φ change.
        let ts = read_timeseries(&p, 10, 0.001, 40, &mut rho, &mut z, &mut notes).unwrap();
        assert_eq!((ts.first_defined, ts.phi_change()), (None, None));
    }
}
