//! The observer hook: which steps an observer sees, stopping early, errors, and that
//! watching a run (a simulation, or an ensemble's lanes) never changes its bits.

use polytube_core::observe::{every, OnReplica, StopFlag};
use polytube_core::{
    DynamicsError, DynamicsParams, Ensemble, Flow, Frame, ModelParams, Observer, RunEnd, Simulation,
};

fn model() -> ModelParams {
    ModelParams {
        n: 2,
        ..ModelParams::default()
    }
}

fn dynamics() -> DynamicsParams {
    DynamicsParams {
        t: 3.0,
        seed: 5,
        clamp_rings: 1,
        ..DynamicsParams::default()
    }
}

fn sim(replica: u64) -> Simulation {
    Simulation::new(&model(), &dynamics(), replica, None).unwrap()
}

fn bits(x: &[[f64; 3]]) -> Vec<[u64; 3]> {
    x.iter().map(|v| v.map(f64::to_bits)).collect()
}

/// Records every call: (what, replica index, step).
#[derive(Default)]
struct Log {
    interval: u64,
    stop_at: Option<u64>,
    fail_at: Option<u64>,
    calls: Vec<(&'static str, usize, u64)>,
}

impl Log {
    fn every(interval: u64) -> Log {
        Log {
            interval,
            ..Log::default()
        }
    }
    fn steps(&self, what: &str) -> Vec<u64> {
        self.calls
            .iter()
            .filter(|c| c.0 == what)
            .map(|c| c.2)
            .collect()
    }
}

impl Observer<DynamicsError> for Log {
    fn interval(&self) -> u64 {
        self.interval
    }
    fn setup(&mut self, f: &Frame) -> Result<(), DynamicsError> {
        self.calls.push(("setup", f.index(), f.step()));
        Ok(())
    }
    fn observe(&mut self, f: &Frame) -> Result<Flow, DynamicsError> {
        self.calls.push(("observe", f.index(), f.step()));
        if self.fail_at == Some(f.step()) {
            return Err(DynamicsError::BlowUp {
                step: f.step(),
                reason: "observer failed".into(),
            });
        }
        Ok(if self.stop_at == Some(f.step()) {
            Flow::Stop
        } else {
            Flow::Continue
        })
    }
    fn finish(&mut self, f: &Frame) -> Result<(), DynamicsError> {
        self.calls.push(("finish", f.index(), f.step()));
        Ok(())
    }
}

/// What the ensemble test records of a frame.
type Seen = (usize, u64, u64, Vec<[u64; 3]>, f64);

fn multiples(k: u64, from: u64, to: u64) -> Vec<u64> {
    (from..=to).filter(|s| s % k == 0).collect()
}

#[test]
fn observers_see_exactly_the_multiples_of_their_interval() {
    let mut s = sim(0);
    let (mut l1, mut l7, mut l100, mut l0) =
        (Log::every(1), Log::every(7), Log::every(100), Log::every(0));
    let end = s
        .run_observed(250, &mut [&mut l1, &mut l7, &mut l100, &mut l0])
        .unwrap();
    assert_eq!(end, RunEnd::Completed);
    assert_eq!(s.steps_done(), 250);
    for (l, k) in [(&l1, 1), (&l7, 7), (&l100, 100)] {
        assert_eq!(l.steps("observe"), multiples(k, 0, 250), "interval {k}");
        assert_eq!(l.steps("setup"), [0]);
        assert_eq!(l.steps("finish"), [250]);
        assert_eq!(l.calls.first().unwrap().0, "setup");
        assert_eq!(l.calls.last().unwrap().0, "finish");
    }
    assert_eq!(l100.steps("observe"), [0, 100, 200]);
    assert!(l0.steps("observe").is_empty());
    assert_eq!(l0.steps("setup"), [0]);
    assert_eq!(l0.steps("finish"), [250]);
}

#[test]
fn a_continued_run_sees_every_step_once() {
    // 120 + 130 steps (and a continuation from a checkpoint) see what one run of 250 sees.
    let mut s = sim(0);
    let mut l7 = Log::every(7);
    s.run_observed(120, &mut [&mut l7]).unwrap();
    s.run_observed(65, &mut [&mut l7]).unwrap();
    let mut resumed = Simulation::from_checkpoint(s.checkpoint()).unwrap();
    resumed.run_observed(65, &mut [&mut l7]).unwrap();
    assert_eq!(l7.steps("observe"), multiples(7, 0, 250));
    assert_eq!(l7.steps("setup"), [0, 120, 185]);
    assert_eq!(l7.steps("finish"), [120, 185, 250]);
}

#[test]
fn stopping_early_stops_at_that_step() {
    let mut s = sim(0);
    let (mut stopper, mut l1) = (Log::every(7), Log::every(1));
    stopper.stop_at = Some(42);
    let end = s.run_observed(250, &mut [&mut stopper, &mut l1]).unwrap();
    assert_eq!(end, RunEnd::Stopped { step: 42 });
    assert!(end.stopped());
    assert_eq!(s.steps_done(), 42);
    // The other observer still saw step 42, and both finished there.
    assert_eq!(l1.steps("observe"), multiples(1, 0, 42));
    assert_eq!(stopper.steps("observe"), multiples(7, 0, 42));
    assert_eq!(l1.steps("finish"), [42]);
    assert_eq!(stopper.steps("finish"), [42]);

    // Stopping at the initial state takes no step.
    let mut s = sim(0);
    let mut stopper = Log::every(5);
    stopper.stop_at = Some(0);
    let end = s.run_observed(10, &mut [&mut stopper]).unwrap();
    assert_eq!((end, s.steps_done()), (RunEnd::Stopped { step: 0 }, 0));
}

#[test]
fn a_raised_stop_flag_stops_the_run() {
    let mut s = sim(0);
    let flag = StopFlag::new();
    let raiser = flag.clone();
    let mut raise = every(1, move |f: &Frame| {
        if f.step() == 17 {
            raiser.raise();
        }
        Ok::<_, DynamicsError>(Flow::Continue)
    });
    let mut stop = flag.clone();
    let end = s
        .run_observed(100, &mut [&mut raise, &mut stop as &mut dyn Observer<_>])
        .unwrap();
    assert_eq!(end, RunEnd::Stopped { step: 17 });
    assert!(flag.is_raised());
}

#[test]
fn an_observer_error_ends_the_run_without_finish() {
    let mut s = sim(0);
    let mut l = Log::every(3);
    l.fail_at = Some(30);
    let err = s.run_observed(100, &mut [&mut l]).unwrap_err();
    assert!(
        matches!(err, DynamicsError::BlowUp { step: 30, .. }),
        "{err}"
    );
    assert_eq!(s.steps_done(), 30);
    assert!(l.steps("finish").is_empty());
}

#[test]
fn observed_runs_are_bit_identical_to_plain_runs() {
    let mut plain = sim(3);
    plain.run(250).unwrap();
    let mut watched = sim(3);
    let mut seen = Vec::new();
    let mut record = every(7, |f: &Frame| {
        seen.push((f.step(), bits(&f.positions()), f.energy(), f.checkpoint()));
        Ok::<_, DynamicsError>(Flow::Continue)
    });
    let mut l1 = Log::every(1);
    watched
        .run_observed(250, &mut [&mut record, &mut l1])
        .unwrap();
    assert_eq!(bits(watched.positions()), bits(plain.positions()));
    assert_eq!(bits(watched.velocities()), bits(plain.velocities()));
    assert_eq!(watched.checkpoint(), plain.checkpoint());
    // Every frame is the state of a plain run at that step.
    let mut again = sim(3);
    for (step, x, e, cp) in seen {
        again.run(step - again.steps_done()).unwrap();
        assert_eq!(x, bits(again.positions()), "step {step}");
        assert_eq!(e, *again.energy());
        assert_eq!(cp, again.checkpoint());
    }
}

#[test]
fn ensemble_lanes_are_observed_as_their_replicas() {
    let replicas = [0u64, 4, 9];
    let mut ens = Ensemble::new(&model(), &dynamics(), &replicas, None).unwrap();
    let mut all = Log::every(50);
    let mut only = OnReplica::new(1, Log::every(7));
    // (index, stream, step, positions, kinetic temperature) of every frame seen.
    let mut frames: Vec<Seen> = Vec::new();
    let mut record = every(25, |f: &Frame| {
        frames.push((
            f.index(),
            f.replica(),
            f.step(),
            bits(&f.positions()),
            f.kinetic_temperature(),
        ));
        Ok::<_, DynamicsError>(Flow::Continue)
    });
    let end = ens
        .run_observed(130, &mut [&mut all, &mut only, &mut record])
        .unwrap();
    assert_eq!(end, RunEnd::Completed);
    // Every replica is observed at every due step, replica after replica.
    let expect: Vec<(usize, u64)> = multiples(50, 0, 130)
        .into_iter()
        .flat_map(|s| (0..3).map(move |r| (r, s)))
        .collect();
    let got: Vec<(usize, u64)> = all
        .calls
        .iter()
        .filter(|c| c.0 == "observe")
        .map(|c| (c.1, c.2))
        .collect();
    assert_eq!(got, expect);
    assert_eq!(all.steps("finish"), [130, 130, 130]);
    // OnReplica sees replica 1 only.
    assert!(only.inner.calls.iter().all(|c| c.1 == 1));
    assert_eq!(only.inner.steps("observe"), multiples(7, 0, 130));
    assert_eq!(only.inner.steps("setup"), [0]);
    // Each lane's frames and final state are its simulation's, bit for bit.
    for (r, &rep) in replicas.iter().enumerate() {
        let mut s = sim(rep);
        for (_, stream, step, x, tk) in frames.iter().filter(|f| f.0 == r) {
            assert_eq!(*stream, rep);
            s.run(step - s.steps_done()).unwrap();
            assert_eq!(*x, bits(s.positions()), "replica {r} step {step}");
            assert_eq!(tk.to_bits(), s.kinetic_temperature().to_bits());
        }
        s.run(130 - s.steps_done()).unwrap();
        assert_eq!(bits(&ens.positions(r)), bits(s.positions()));
        assert_eq!(ens.checkpoint(r), s.checkpoint());
    }
    let mut plain = Ensemble::new(&model(), &dynamics(), &replicas, None).unwrap();
    plain.run(130).unwrap();
    for r in 0..3 {
        assert_eq!(bits(&plain.positions(r)), bits(&ens.positions(r)));
    }
}

#[test]
fn stopping_an_ensemble_stops_every_lane() {
    let mut ens = Ensemble::new(&model(), &dynamics(), &[1, 2], None).unwrap();
    let mut stopper = Log::every(10);
    stopper.stop_at = Some(60);
    let mut only = OnReplica::new(0, stopper);
    let end = ens.run_observed(500, &mut [&mut only]).unwrap();
    assert_eq!(end, RunEnd::Stopped { step: 60 });
    assert_eq!(ens.steps_done(), 60);
    assert_eq!(only.inner.steps("finish"), [60]);
}

#[test]
fn a_stop_flag_keeps_its_reason_until_cleared() {
    let flag = StopFlag::new();
    assert_eq!(flag.requested(), None);
    let other = flag.clone();
    other.request(15);
    assert_eq!((flag.requested(), flag.is_raised()), (Some(15), true));
    flag.clear();
    assert!(!other.is_raised());
    flag.request(0);
    assert_eq!(other.requested(), Some(1));
    flag.handle().store(2, std::sync::atomic::Ordering::SeqCst);
    assert_eq!(other.requested(), Some(2));
}
