//! Running a sweep's tasks: (point, replica) pairs on a thread pool, fresh replicas in
//! SIMD lanes where that pays off, a line per finished point.

use super::folder::Sweep;
use super::plan::PointSpec;
use super::status::{replica_dirs, replica_state, Failure, ReplicaState};
use crate::progress::ProgressFactory;
use crate::rundir::Summary;
use crate::schedule::{run_jobs, Job};
use anyhow::Result;
use polytube_io::error::InputError;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// What a call of [`Sweep::run_tasks`] did.
#[derive(Debug, Clone, Default)]
pub struct RunReport {
    /// Points that were already finished.
    pub skipped: usize,
    /// Points run (or continued) to the end in this call.
    pub finished: usize,
    /// Points with a failed replica: (index, message).
    pub failed: Vec<(usize, String)>,
}

impl Sweep {
    /// Runs the given tasks (points, all replicas each) on a pool of `threads` (all cores
    /// by default), (point, replica) pairs in parallel (fresh replicas of points that
    /// differ at most in T and seed in SIMD lanes when that pays off), skipping finished
    /// replicas and resuming started ones. Shows one progress bar and a line per finished point;
    /// rewrites `index.json` at the end.
    pub fn run_tasks(
        &self,
        tasks: &[usize],
        threads: Option<usize>,
        progress: &dyn ProgressFactory,
    ) -> Result<RunReport> {
        let parts: Vec<(usize, Range<usize>)> =
            tasks.iter().map(|&i| (i, 0..self.plan.replicas)).collect();
        self.run_parts(&parts, threads, progress, None)
    }

    /// Runs the given replicas of points, `(point, replicas)`, as [`Sweep::run_tasks`]
    /// runs whole points (a point's report counts the replicas given only). A replica that
    /// fails leaves a `failure.json` in its run directory with the error and `log`, the
    /// path of this process's log if it has one (`index.json` and [`super::collect`] show
    /// the point as failed, with both, until it runs again).
    pub fn run_parts(
        &self,
        parts: &[(usize, Range<usize>)],
        threads: Option<usize>,
        progress: &dyn ProgressFactory,
        log: Option<&str>,
    ) -> Result<RunReport> {
        struct Pending {
            point: usize,
            replica: usize,
            dir: PathBuf,
            state: ReplicaState,
        }
        let mut report = RunReport::default();
        let mut pending = Vec::new();
        let mut pending_points = Vec::new();
        for (i, range) in parts {
            let i = *i;
            if i >= self.points.len() {
                return Err(InputError::new(format!(
                    "task {i} does not exist: the plan has {} (0 … {})",
                    self.points.len(),
                    self.points.len().saturating_sub(1)
                ))
                .into());
            }
            self.prepare_point(i)?;
            let target = self.points[i].1.dynamics.steps;
            let mut any = false;
            for (r, d) in replica_dirs(&self.point_dir(i), self.plan.replicas)
                .into_iter()
                .enumerate()
                .filter(|(r, _)| range.contains(r))
            {
                let state = replica_state(&d, target)?;
                if state != ReplicaState::Done {
                    Failure::clear(&d)?;
                    any = true;
                    pending.push(Pending {
                        point: i,
                        replica: r,
                        dir: d,
                        state,
                    });
                }
            }
            if any {
                pending_points.push(i);
            } else {
                report.skipped += 1;
            }
        }
        let total_steps: u64 = pending
            .iter()
            .map(|j| {
                let target = self.points[j.point].1.dynamics.steps;
                match j.state {
                    ReplicaState::Resume(s) => target.saturating_sub(s),
                    _ => target,
                }
            })
            .sum();
        let show_bar = self.points.first().is_some_and(|(_, c)| c.output.progress);
        let progress = progress.start(total_steps, pending_points.len(), show_bar);
        if report.skipped > 0 {
            progress.line(&format!(
                "polytube sweep: {} of {} point{} already done",
                report.skipped,
                parts.len(),
                if parts.len() == 1 { "" } else { "s" }
            ));
        }
        let resumed: Vec<u64> = pending
            .iter()
            .filter_map(|j| match j.state {
                ReplicaState::Resume(s) => Some(s),
                _ => None,
            })
            .collect();
        if let (Some(lo), Some(hi)) = (resumed.iter().min(), resumed.iter().max()) {
            progress.line(&format!(
                "polytube sweep: {} replica{} continue from {} checkpoint{} (steps {lo} … {hi})",
                resumed.len(),
                if resumed.len() == 1 { "" } else { "s" },
                if resumed.len() == 1 { "its" } else { "their" },
                if resumed.len() == 1 { "" } else { "s" },
            ));
        }
        let mut remaining: BTreeMap<usize, AtomicUsize> = BTreeMap::new();
        for j in &pending {
            remaining
                .entry(j.point)
                .or_insert_with(|| AtomicUsize::new(0))
                .fetch_add(1, Ordering::Relaxed);
        }
        let jobs: Vec<Job> = pending
            .iter()
            .map(|j| Job {
                dir: j.dir.clone(),
                replica: j.replica as u64,
                config: &self.points[j.point].1,
                resume: matches!(j.state, ReplicaState::Resume(_)),
            })
            .collect();
        let results: Mutex<BTreeMap<usize, ReplicaResults>> = Mutex::new(BTreeMap::new());
        let start = Instant::now();
        let on_done = |i: usize, r: &Result<Summary>| {
            let job = &pending[i];
            let r = match r {
                Ok(s) => Ok(s.clone()),
                Err(e) => Err(polytube_io::error::one_line(e)),
            };
            let mut all = results.lock().unwrap_or_else(|p| p.into_inner());
            all.entry(job.point).or_default().push((job.replica, r));
            let left = remaining
                .get(&job.point)
                .map_or(0, |c| c.fetch_sub(1, Ordering::AcqRel) - 1);
            if left == 0 {
                let list = all.entry(job.point).or_default();
                list.sort_by_key(|x| x.0);
                let line = point_line(
                    &self.points[job.point].0,
                    list,
                    start.elapsed().as_secs_f64(),
                );
                drop(all);
                progress.item_done(&line);
            }
        };
        run_jobs(&jobs, threads, progress.as_ref(), &on_done)?;
        progress.finish();
        let results = results.into_inner().unwrap_or_else(|p| p.into_inner());
        for (point, list) in &results {
            if list.iter().all(|(_, res)| res.is_ok()) {
                report.finished += 1;
                continue;
            }
            report.failed.push((*point, replica_errors(list)));
            if crate::rundir::stop_flag().requested().is_some() {
                // Stopped on request (a signal: Slurm's scancel, a time limit), not failed.
                continue;
            }
            let dirs = replica_dirs(&self.point_dir(*point), self.plan.replicas);
            for (r, res) in list {
                if let Err(e) = res {
                    let failure = Failure {
                        error: e.clone(),
                        log: log.map(str::to_string),
                    };
                    failure.write(&dirs[*r])?;
                }
            }
        }
        self.write_index()?;
        Ok(report)
    }
}

/// The results of a point's replicas: (replica, summary or error message).
type ReplicaResults = Vec<(usize, Result<Summary, String>)>;

/// The errors of a point's replicas in one line, `replica R: error` joined by `; `, and
/// the replicas that failed with the same message (those of one SIMD lane group, whose
/// message names every directory of the group) under one `replicas R, S, …:`.
fn replica_errors(results: &[(usize, Result<Summary, String>)]) -> String {
    let mut groups: Vec<(Vec<usize>, &str)> = Vec::new();
    for (r, res) in results {
        let Err(e) = res else { continue };
        match groups.iter_mut().find(|g| g.1 == e.as_str()) {
            Some(g) => g.0.push(*r),
            None => groups.push((vec![*r], e)),
        }
    }
    groups
        .iter()
        .map(|(rs, e)| {
            let list: Vec<String> = rs.iter().map(|r| r.to_string()).collect();
            let s = if rs.len() > 1 { "s" } else { "" };
            format!("replica{s} {}: {e}", list.join(", "))
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// The line printed when a point finishes.
fn point_line(
    spec: &PointSpec,
    results: &[(usize, Result<Summary, String>)],
    elapsed: f64,
) -> String {
    let ok: Vec<&Summary> = results
        .iter()
        .filter_map(|(_, r)| r.as_ref().ok())
        .collect();
    if ok.len() < results.len() {
        return format!(
            "point {} ({}): FAILED: {}",
            spec.dir_name,
            spec.params_text(),
            replica_errors(results)
        );
    }
    let n = ok.len().max(1) as f64;
    let e = ok.iter().map(|s| s.energy.total).sum::<f64>() / n;
    let (cyl, part, full) = ok.iter().fold((0, 0, 0), |a, s| {
        (
            a.0 + s.rings.cylinder,
            a.1 + s.rings.partial,
            a.2 + s.rings.full,
        )
    });
    format!(
        "point {} ({}) done at {elapsed:.1} s: {} replica{}, mean E = {e:.4}, rings {cyl} cylinder / {part} partial / {full} full",
        spec.dir_name,
        spec.params_text(),
        ok.len(),
        if ok.len() == 1 { "" } else { "s" },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replicas_with_one_message_are_named_once() {
        let err = |m: &str| Err::<Summary, String>(m.to_string());
        let results = vec![
            (0, err("stopped in a, b")),
            (1, err("stopped in a, b")),
            (2, err("other")),
        ];
        assert_eq!(
            replica_errors(&results),
            "replicas 0, 1: stopped in a, b; replica 2: other"
        );
    }
}
