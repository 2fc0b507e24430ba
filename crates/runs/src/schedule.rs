//! The one scheduler of replicas, for `polytube run --replicas` and for sweeps alike.
//!
//! A [`Job`] is one replica of one configuration in its run directory, new or resumed.
//! [`run_jobs`] runs a list of them on a thread pool. New replicas whose configurations
//! [`can_share_lanes`] (the same model and steps, dynamics that differ at most in T and
//! seed) form a family; a family of n is cut into ⌈n / L⌉ groups of near-equal size (L the lanes of
//! its precision, [`lanes_for`](polytube_core::ensemble::lanes_for)),
//! and a group that [`lanes_pay_off`] runs as one ensemble in SIMD lanes, the others one
//! by one. Resumed replicas form families in the same way among themselves, by
//! configuration and by the step their checkpoints stand at (a study extended with more
//! steps continues in lanes); a checkpoint that cannot be read runs alone, where its error
//! is reported. Every replica writes the same files, bit for bit, whichever way it ran:
//! the grouping is a matter of speed only.

use crate::progress::Progress;
use crate::rundir::{
    can_share_lanes, checkpoint_step, lanes_pay_off, run_ensemble, run_replica, Summary,
};
use anyhow::{Context, Result};
use polytube_io::config::RunConfig;
use polytube_io::error::{exit_status, one_line, InputError};
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::Mutex;

/// One replica to run.
#[derive(Debug, Clone)]
pub struct Job<'a> {
    /// Its run directory.
    pub dir: PathBuf,
    /// Its replica index (selects the noise stream).
    pub replica: u64,
    /// Its configuration.
    pub config: &'a RunConfig,
    /// Continue from the directory's checkpoint instead of starting afresh.
    pub resume: bool,
}

/// The units of work: lists of job indices, each run as one ensemble (more than one) or
/// alone (one).
pub fn units(jobs: &[Job]) -> Vec<Vec<usize>> {
    // Families by (resumed from step, configuration); new jobs start at step 0.
    let mut families: Vec<(Option<u64>, Vec<usize>)> = Vec::new();
    let mut units: Vec<Vec<usize>> = Vec::new();
    for (i, j) in jobs.iter().enumerate() {
        let from = if j.resume {
            match checkpoint_step(&j.dir) {
                Some(step) => Some(step),
                None => {
                    units.push(vec![i]);
                    continue;
                }
            }
        } else {
            None
        };
        if let Some((_, f)) = families.iter_mut().find(|(s, f)| {
            *s == from
                && jobs[f[0]].resume == j.resume
                && can_share_lanes(jobs[f[0]].config, j.config)
        }) {
            f.push(i);
        } else {
            families.push((from, vec![i]));
        }
    }
    for (_, f) in families {
        let precision = jobs[f[0]].config.dynamics.precision;
        let lanes = polytube_core::ensemble::lanes_for(precision);
        let groups = f.len().div_ceil(lanes);
        let (base, extra) = (f.len() / groups, f.len() % groups);
        let mut rest = &f[..];
        for g in 0..groups {
            let (chunk, tail) = rest.split_at(base + usize::from(g < extra));
            rest = tail;
            if chunk.len() > 1 && lanes_pay_off(chunk.len(), precision) {
                units.push(chunk.to_vec());
            } else {
                units.extend(chunk.iter().map(|&i| vec![i]));
            }
        }
    }
    units
}

/// Runs `jobs` on `threads` threads (default: all cores), reporting replica-steps to
/// `progress` and calling `on_done(index, result)` as each job ends. Returns every job's
/// result, in the order of `jobs`. A failure of one job does not stop the others.
pub fn run_jobs(
    jobs: &[Job],
    threads: Option<usize>,
    progress: &dyn Progress,
    on_done: &(dyn Fn(usize, &Result<Summary>) + Sync),
) -> Result<Vec<Result<Summary>>> {
    let results: Mutex<Vec<Option<Result<Summary>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    let units = units(jobs);
    let inc = |n: u64| progress.steps(n);
    let work = |unit: &Vec<usize>| {
        let outcome: Vec<(usize, Result<Summary>)> = if let [i] = unit[..] {
            let j = &jobs[i];
            vec![(i, run_replica(j.config, &j.dir, j.replica, j.resume, &inc))]
        } else {
            let list: Vec<(PathBuf, u64, &RunConfig)> = unit
                .iter()
                .map(|&i| (jobs[i].dir.clone(), jobs[i].replica, jobs[i].config))
                .collect();
            match run_ensemble(&list, jobs[unit[0]].resume, &inc) {
                Ok(sums) => unit.iter().copied().zip(sums.into_iter().map(Ok)).collect(),
                Err(e) if polytube_io::error::interrupted(&e).is_some() => {
                    let stop = polytube_io::error::interrupted(&e).cloned();
                    unit.iter()
                        .map(|&i| (i, Err(anyhow::Error::new(stop.clone().expect("checked")))))
                        .collect()
                }
                Err(e) => {
                    let msg = one_line(&e);
                    let input = exit_status(&e) == 2;
                    unit.iter()
                        .map(|&i| {
                            let err = if input {
                                anyhow::Error::new(InputError::new(msg.clone()))
                            } else {
                                anyhow::anyhow!("{msg}")
                            };
                            (i, Err(err))
                        })
                        .collect()
                }
            }
        };
        for (i, r) in outcome {
            on_done(i, &r);
            results.lock().unwrap_or_else(|p| p.into_inner())[i] = Some(r);
        }
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .context("cannot start the thread pool")?;
    pool.install(|| units.par_iter().for_each(work));
    Ok(results
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(t: f64, n: usize) -> RunConfig {
        let mut c = RunConfig::default();
        c.dynamics.t = t;
        c.model.n = n;
        c
    }

    #[test]
    fn mixed_precision_families_fill_sixteen_lanes() {
        let mut m = config(3.0, 6);
        m.dynamics.precision = polytube_core::Precision::Mixed;
        let d = config(3.0, 6);
        let mut jobs = Vec::new();
        for r in 0..20 {
            for c in [&m, &d] {
                jobs.push(Job {
                    dir: PathBuf::new(),
                    replica: r,
                    config: c,
                    resume: false,
                });
            }
        }
        let u = units(&jobs);
        let sizes = |precision| {
            let mut s: Vec<usize> = u
                .iter()
                .filter(|g| jobs[g[0]].config.dynamics.precision == precision)
                .map(Vec::len)
                .collect();
            s.sort();
            s
        };
        // The precisions never share a group: 20 mixed replicas make two groups of ten
        // (16 lanes each), 20 double ones three groups of 7, 7 and 6 (8 lanes each).
        assert!(u
            .iter()
            .all(|g| g.iter().all(|&i| jobs[i].config == jobs[g[0]].config)));
        assert_eq!(sizes(polytube_core::Precision::Mixed), vec![10, 10]);
        assert_eq!(sizes(polytube_core::Precision::F64), vec![6, 7, 7]);
    }

    #[test]
    fn families_are_cut_into_even_groups_and_unreadable_resumes_run_alone() {
        let a = config(3.0, 6);
        let b = config(6.0, 6);
        let c = config(3.0, 7);
        let mut jobs = Vec::new();
        for r in 0..5 {
            jobs.push(Job {
                dir: PathBuf::new(),
                replica: r,
                config: &a,
                resume: false,
            });
            jobs.push(Job {
                dir: PathBuf::new(),
                replica: r,
                config: &b,
                resume: false,
            });
        }
        jobs.push(Job {
            dir: PathBuf::new(),
            replica: 0,
            config: &c,
            resume: false,
        });
        jobs.push(Job {
            dir: PathBuf::new(),
            replica: 1,
            config: &a,
            resume: true,
        });
        let u = units(&jobs);
        // Every job exactly once.
        let mut all: Vec<usize> = u.iter().flatten().copied().collect();
        all.sort();
        assert_eq!(all, (0..jobs.len()).collect::<Vec<_>>());
        // The resumed job (its checkpoint cannot be read) and the lone N = 7 job run alone.
        assert!(u.contains(&vec![11]));
        assert!(u.contains(&vec![10]));
        // The ten jobs of T = 3 and 6 at N = 6 share one family: two groups of five when
        // five lanes pay off, else ten single runs.
        let groups: Vec<&Vec<usize>> = u.iter().filter(|g| g.len() > 1).collect();
        if lanes_pay_off(5, polytube_core::Precision::F64) {
            assert_eq!(groups.len(), 2);
            assert!(groups.iter().all(|g| g.len() == 5));
        } else {
            assert!(groups.is_empty());
        }
    }
}
