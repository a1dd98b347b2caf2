//! Replay buffers against a naive model: every sampled frame encodes its (episode, step), so a
//! test knows exactly which frames came back and checks them, with n-step returns, discounts,
//! feedback and priorities, against a log of everything pushed.

use agir_learn::replay::{
    Batch, NStep, PrioritizedReplay, PriorityConfig, Replay, ReplayBuffer, ReplayConfig,
    ReplayError,
};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_pcg::Pcg64;
use std::collections::{BTreeMap, BTreeSet};

const FRAME_LEN: usize = 4;

/// The frame of step `step` of episode `episode`: both in clear, a checksum and a marker.
fn frame(episode: usize, step: usize) -> [u8; FRAME_LEN] {
    let (e, s) = (episode as u8, step as u8);
    [e, s, e ^ s ^ 0x5a, 0xa5]
}

/// How an episode ends.
#[derive(Clone, Copy, Debug, PartialEq)]
enum End {
    Terminated,
    Truncated,
    /// The next episode starts while this one goes on.
    Abandoned,
}

/// One pushed step, as the model remembers it.
#[derive(Clone, Copy, Debug)]
struct Step {
    action: u32,
    reward: f32,
    terminated: bool,
    truncated: bool,
    rejected: bool,
}

/// Everything pushed, by position: the (episode, step) of each frame and the step leaving it.
#[derive(Default)]
struct Log {
    frames: Vec<(usize, usize)>,
    steps: Vec<Option<Step>>,
    episodes: usize,
}

impl Log {
    /// Plays one episode of `len` steps into `buf` and the log.
    fn play(&mut self, buf: &mut dyn Replay, len: usize, end: End) {
        let e = self.episodes;
        self.episodes += 1;
        if let Some(&(_, 0)) = self.frames.last() {
            // An episode without a step: the buffer replaces its first frame.
            self.frames.pop();
            self.steps.pop();
        }
        buf.start_episode(&frame(e, 0)).unwrap();
        self.frames.push((e, 0));
        self.steps.push(None);
        for t in 1..=len {
            let last = t == len;
            let step = Step {
                action: (e * 7 + t) as u32 % 5,
                reward: (e % 3) as f32 + t as f32 * 0.25,
                terminated: last && end == End::Terminated,
                truncated: last && end == End::Truncated,
                rejected: (e + t).is_multiple_of(3),
            };
            buf.push(
                step.action,
                step.reward,
                step.terminated,
                step.truncated,
                step.rejected,
                &frame(e, t),
            )
            .unwrap();
            *self.steps.last_mut().unwrap() = Some(step);
            self.frames.push((e, t));
            self.steps.push(None);
        }
    }

    /// The frame stack of position `pos`, oldest first, padded with the episode's first frame.
    fn stack(&self, pos: usize, k: usize) -> Vec<u8> {
        let (e, t) = self.frames[pos];
        (0..k)
            .flat_map(|i| frame(e, t.saturating_sub(k - 1 - i)))
            .collect()
    }

    /// Whether the model may return `pos` from a ring of `capacity` frames.
    fn sampleable(&self, pos: usize, capacity: usize, k: usize) -> bool {
        let oldest = self.frames.len().saturating_sub(capacity);
        let Some((_, t)) = self.frames.get(pos).copied() else {
            return false;
        };
        self.steps[pos].is_some() && pos + 1 < self.frames.len() && pos - t.min(k - 1) >= oldest
    }

    /// The n-step return, bootstrap discount, bootstrap position and termination from `pos`.
    fn n_step(&self, pos: usize, n_step: NStep) -> (f32, f32, usize, bool) {
        let (mut g, mut discount, mut q) = (0.0f32, 1.0f32, pos);
        for _ in 0..n_step.n {
            let Some(step) = self.steps[q] else { break };
            g += discount * step.reward;
            q += 1;
            if step.terminated {
                return (g, 0.0, q, true);
            }
            discount *= n_step.gamma;
            if step.truncated {
                break;
            }
        }
        (g, discount, q, false)
    }

    /// Checks every item of `batch` against the model.
    fn check(&self, batch: &Batch, config: &ReplayConfig, n_step: NStep) {
        let k = config.frame_stack;
        for b in 0..batch.len() {
            let pos = batch.indices[b];
            assert!(
                self.sampleable(pos, config.capacity, k),
                "position {pos} should not be sampled"
            );
            assert_eq!(
                batch.obs_of(b).unwrap(),
                &self.stack(pos, k)[..],
                "obs of {pos}"
            );
            let step = self.steps[pos].unwrap();
            assert_eq!(batch.actions[b], step.action);
            assert_eq!(batch.rejected[b], step.rejected);
            let (g, discount, end, terminated) = self.n_step(pos, n_step);
            assert!((batch.rewards[b] - g).abs() < 1e-5, "return of {pos}");
            assert!(
                (batch.discounts[b] - discount).abs() < 1e-6,
                "discount of {pos}"
            );
            assert_eq!(batch.terminated[b], terminated);
            assert_eq!(
                batch.next_obs_of(b).unwrap(),
                &self.stack(end, k)[..],
                "next obs of {pos}"
            );
        }
    }
}

fn config(capacity: usize, frame_stack: usize, n_step: NStep) -> ReplayConfig {
    ReplayConfig {
        capacity,
        frame_len: FRAME_LEN,
        frame_stack,
        n_step,
    }
}

/// Episode lengths and ends that mix short, long, terminated, truncated and abandoned.
fn schedule(i: usize) -> (usize, End) {
    let len = [1, 4, 2, 7, 3, 1, 5][i % 7];
    let end = [End::Terminated, End::Truncated, End::Abandoned][i % 3];
    (len, end)
}

#[test]
fn frame_stacks_never_cross_episodes_or_the_overwrite_point() {
    let n_step = NStep { n: 3, gamma: 0.9 };
    let config = config(13, 3, n_step);
    let mut buf = ReplayBuffer::new(config).unwrap();
    let mut log = Log::default();
    let mut rng = Pcg64::seed_from_u64(3);
    let mut batch = Batch::new();
    let mut seen = BTreeSet::new();
    for i in 0..60 {
        let (len, end) = schedule(i);
        log.play(&mut buf, len, end);
        assert!(buf.len() <= buf.capacity());
        let expected: BTreeSet<usize> = (0..log.frames.len())
            .filter(|&p| log.sampleable(p, config.capacity, 3))
            .collect();
        assert_eq!(buf.transitions(), expected.len(), "after episode {i}");
        for _ in 0..20 {
            buf.sample(buf.transitions(), &mut rng, &mut batch).unwrap();
            log.check(&batch, &config, n_step);
            assert!(batch.weights.iter().all(|&w| w == 1.0));
            seen.extend(batch.indices.iter().copied());
        }
    }
    // Uniform sampling reaches every transition: each is in the ring after its episode.
    let total_transitions = log.steps.iter().filter(|s| s.is_some()).count();
    assert_eq!(seen.len(), total_transitions);
}

#[test]
fn terminal_transitions_bootstrap_from_the_stored_last_frame_with_discount_zero() {
    let config = config(20, 3, NStep::one_step(0.5));
    let mut buf = ReplayBuffer::new(config).unwrap();
    buf.start_episode(&frame(0, 0)).unwrap();
    buf.push(1, 1.0, false, false, false, &frame(0, 1)).unwrap();
    buf.push(2, 5.0, true, false, true, &frame(0, 2)).unwrap();
    buf.start_episode(&frame(1, 0)).unwrap();
    let mut batch = Batch::new();
    let mut rng = Pcg64::seed_from_u64(0);
    let mut found = false;
    for _ in 0..50 {
        buf.sample(2, &mut rng, &mut batch).unwrap();
        for b in 0..2 {
            if batch.indices[b] == 1 {
                found = true;
                assert_eq!(
                    batch.obs_of(b).unwrap(),
                    [frame(0, 0), frame(0, 0), frame(0, 1)].concat()
                );
                assert_eq!(
                    batch.next_obs_of(b).unwrap(),
                    [frame(0, 0), frame(0, 1), frame(0, 2)].concat()
                );
                assert_eq!((batch.actions[b], batch.rewards[b]), (2, 5.0));
                assert_eq!(batch.discounts[b], 0.0);
                assert!(batch.terminated[b] && batch.rejected[b]);
            }
        }
    }
    assert!(found);
    // The episode's last frame and the new first frame are not transitions.
    assert_eq!(buf.transitions(), 2);
}

/// All sampled (return, discount, bootstrap frame step) by position, over many batches.
fn n_step_targets(buf: &ReplayBuffer, n_step: NStep) -> BTreeMap<usize, (f32, f32, u8, bool)> {
    let mut rng = Pcg64::seed_from_u64(1);
    let mut batch = Batch::new();
    let mut targets = BTreeMap::new();
    for _ in 0..100 {
        buf.sample_with(buf.transitions(), n_step, &mut rng, &mut batch)
            .unwrap();
        for b in 0..batch.len() {
            let next = batch.next_obs_of(b).unwrap();
            let newest_step = next[next.len() - FRAME_LEN + 1];
            targets.insert(
                batch.indices[b],
                (
                    batch.rewards[b],
                    batch.discounts[b],
                    newest_step,
                    batch.terminated[b],
                ),
            );
        }
    }
    targets
}

#[test]
fn n_step_returns_match_hand_computed_values() {
    let mut buf = ReplayBuffer::new(config(50, 1, NStep::one_step(0.5))).unwrap();
    // Episode 0 (positions 0..=4): rewards 1, 2, 4, 8, terminated.
    buf.start_episode(&frame(0, 0)).unwrap();
    for (t, r) in [1.0, 2.0, 4.0, 8.0].into_iter().enumerate() {
        buf.push(0, r, t == 3, false, false, &frame(0, t + 1))
            .unwrap();
    }
    // Episode 1 (positions 5..=7): rewards 1, 1, truncated.
    buf.start_episode(&frame(1, 0)).unwrap();
    buf.push(0, 1.0, false, false, false, &frame(1, 1)).unwrap();
    buf.push(0, 1.0, false, true, false, &frame(1, 2)).unwrap();
    let targets = n_step_targets(&buf, NStep { n: 3, gamma: 0.5 });
    let expected = BTreeMap::from([
        // 1 + 0.5 * 2 + 0.25 * 4, bootstrap from step 3 with 0.5^3.
        (0, (3.0, 0.125, 3, false)),
        // 2 + 0.5 * 4 + 0.25 * 8, terminated inside the window: no bootstrap.
        (1, (6.0, 0.0, 4, true)),
        (2, (8.0, 0.0, 4, true)),
        (3, (8.0, 0.0, 4, true)),
        // Truncation ends the window but keeps the bootstrap.
        (5, (1.5, 0.25, 2, false)),
        (6, (1.0, 0.5, 2, false)),
    ]);
    assert_eq!(targets, expected);
    // One-step targets from the config.
    let one = n_step_targets(&buf, NStep::one_step(0.5));
    assert_eq!(one[&0], (1.0, 0.5, 1, false));
    assert_eq!(one[&3], (8.0, 0.0, 4, true));
}

#[test]
fn an_episode_still_going_on_gives_shorter_windows_at_its_newest_frame() {
    let mut buf = ReplayBuffer::new(config(50, 2, NStep { n: 3, gamma: 0.5 })).unwrap();
    buf.start_episode(&frame(0, 0)).unwrap();
    buf.push(0, 1.0, false, false, false, &frame(0, 1)).unwrap();
    buf.push(0, 1.0, false, false, false, &frame(0, 2)).unwrap();
    let targets = n_step_targets(&buf, NStep { n: 3, gamma: 0.5 });
    assert_eq!(targets[&0], (1.5, 0.25, 2, false));
    assert_eq!(targets[&1], (1.0, 0.5, 2, false));
}

fn filled(capacity: usize, episodes: usize) -> (ReplayBuffer, PrioritizedReplay) {
    let config = config(capacity, 3, NStep { n: 2, gamma: 0.9 });
    let mut uniform = ReplayBuffer::new(config).unwrap();
    let mut prioritized = PrioritizedReplay::new(config, PriorityConfig::default()).unwrap();
    let (mut a, mut b) = (Log::default(), Log::default());
    for i in 0..episodes {
        let (len, end) = schedule(i);
        a.play(&mut uniform, len, end);
        b.play(&mut prioritized, len, end);
    }
    (uniform, prioritized)
}

#[test]
fn the_same_seed_draws_the_same_batches() {
    let (uniform, prioritized) = filled(40, 20);
    let draw = |seed: u64| {
        let mut rng = Pcg64::seed_from_u64(seed);
        let (mut u, mut p) = (Batch::new(), Batch::new());
        uniform.sample(16, &mut rng, &mut u).unwrap();
        prioritized.sample(16, 10, &mut rng, &mut p).unwrap();
        (u, p)
    };
    assert_eq!(draw(5), draw(5));
    assert_ne!(draw(5).0.indices, draw(6).0.indices);
}

#[test]
fn checkpoints_restore_the_exact_buffer_and_position() {
    let (mut uniform, mut prioritized) = filled(40, 20);
    let mut rng = Pcg64::seed_from_u64(0);
    let mut batch = Batch::new();
    prioritized.sample(8, 0, &mut rng, &mut batch).unwrap();
    let errors: Vec<f32> = (0..8).map(|i| i as f32 - 3.0).collect();
    prioritized
        .update_priorities(&batch.indices, &errors)
        .unwrap();

    let mut uniform_back: ReplayBuffer =
        serde_json::from_str(&serde_json::to_string(&uniform).unwrap()).unwrap();
    let mut prioritized_back: PrioritizedReplay =
        serde_json::from_str(&serde_json::to_string(&prioritized).unwrap()).unwrap();
    assert_eq!(uniform_back, uniform);
    assert_eq!(prioritized_back, prioritized);

    // The restored buffers go on exactly as the originals: same pushes, same samples.
    for buf in [
        &mut uniform as &mut dyn Replay,
        &mut uniform_back,
        &mut prioritized,
        &mut prioritized_back,
    ] {
        buf.start_episode(&frame(99, 0)).unwrap();
        buf.push(1, 0.5, false, false, false, &frame(99, 1))
            .unwrap();
    }
    let draw = |buf: &dyn Replay| {
        let mut rng = Pcg64::seed_from_u64(42);
        let mut batch = Batch::new();
        buf.sample_batch(16, 1000, &mut rng, &mut batch).unwrap();
        batch
    };
    assert_eq!(draw(&uniform_back), draw(&uniform));
    assert_eq!(draw(&prioritized_back), draw(&prioritized));
}

#[test]
fn corrupt_checkpoints_are_errors() {
    let (uniform, prioritized) = filled(40, 20);
    let mut value = serde_json::to_value(&uniform).unwrap();
    value["frames"].as_array_mut().unwrap().pop();
    let err = serde_json::from_value::<ReplayBuffer>(value).unwrap_err();
    assert!(
        err.to_string().contains("corrupt replay checkpoint"),
        "{err}"
    );

    let mut value = serde_json::to_value(&prioritized).unwrap();
    value["tree"]["leaves"][0] = serde_json::json!(0.0);
    value["tree"]["leaves"][1] = serde_json::json!(0.0);
    value["tree"]["leaves"][2] = serde_json::json!(0.0);
    assert!(serde_json::from_value::<PrioritizedReplay>(value).is_err());

    let mut value = serde_json::to_value(&uniform).unwrap();
    value["config"]["frame_stack"] = serde_json::json!(0);
    assert!(serde_json::from_value::<ReplayBuffer>(value).is_err());
}

/// A prioritised buffer with the transitions of one episode of `steps` steps, frame stack 1,
/// alpha 1 and eps 0.5 so that priorities are |delta| + 0.5.
fn hand_made(steps: usize) -> PrioritizedReplay {
    let priority = PriorityConfig {
        alpha: 1.0,
        beta0: 0.5,
        beta_steps: 10,
        eps: 0.5,
    };
    let mut buf = PrioritizedReplay::new(config(20, 1, NStep::one_step(0.9)), priority).unwrap();
    buf.start_episode(&frame(0, 0)).unwrap();
    for t in 1..=steps {
        buf.push(0, 0.0, false, false, false, &frame(0, t)).unwrap();
    }
    buf
}

#[test]
fn new_transitions_get_the_largest_priority_seen() {
    let mut buf = hand_made(3);
    assert_eq!(buf.priority_of(0), Some(1.0));
    assert_eq!(buf.priority_of(3), None); // the newest frame has no transition yet
    assert_eq!(
        buf.update_priorities(&[0, 1, 2], &[3.5, -0.5, 0.0])
            .unwrap(),
        3
    );
    assert_eq!(
        [0, 1, 2].map(|i| buf.priority_of(i).unwrap()),
        [4.0, 1.0, 0.5]
    );
    assert_eq!(buf.max_priority(), 4.0);
    assert_eq!(buf.total_priority(), 5.5);
    buf.push(0, 0.0, false, false, false, &frame(0, 4)).unwrap();
    assert_eq!(buf.priority_of(3), Some(4.0));
}

#[test]
fn importance_weights_are_normalised_by_the_rarest_transition() {
    let mut buf = hand_made(4);
    buf.update_priorities(&[0, 1, 2, 3], &[0.5, 1.5, 3.5, 7.5])
        .unwrap(); // p = 1, 2, 4, 8
    let mut rng = Pcg64::seed_from_u64(9);
    let mut batch = Batch::new();
    // beta_at(5) = 0.5 + 0.5 * 0.5 = 0.75: w = (p / 1)^-0.75.
    let mut counts = [0usize; 4];
    for _ in 0..5000 {
        buf.sample(3, 5, &mut rng, &mut batch).unwrap();
        for b in 0..3 {
            let i = batch.indices[b];
            counts[i] += 1;
            let p = [1.0f64, 2.0, 4.0, 8.0][i];
            assert!((f64::from(batch.weights[b]) - p.powf(-0.75)).abs() < 1e-6);
        }
    }
    let total = counts.iter().sum::<usize>() as f64;
    for (i, &c) in counts.iter().enumerate() {
        let expected = [1.0, 2.0, 4.0, 8.0][i] / 15.0;
        assert!(
            (c as f64 / total - expected).abs() < 0.02,
            "{i}: {counts:?}"
        );
    }
    // At the end of the schedule beta is 1.
    buf.sample(1, 10, &mut rng, &mut batch).unwrap();
    let p = [1.0f32, 2.0, 4.0, 8.0][batch.indices[0]];
    assert!((batch.weights[0] - 1.0 / p).abs() < 1e-6);
}

#[test]
fn stratified_sampling_draws_one_transition_per_segment() {
    let buf = hand_made(6); // six transitions of priority 1
    let mut rng = Pcg64::seed_from_u64(4);
    let mut batch = Batch::new();
    for _ in 0..20 {
        buf.sample(6, 0, &mut rng, &mut batch).unwrap();
        // Segment j of the mass holds exactly transition j.
        assert_eq!(batch.indices, [0, 1, 2, 3, 4, 5]);
    }
}

#[test]
fn overwritten_transitions_lose_their_priority_and_stale_updates_are_skipped() {
    let config = config(6, 2, NStep::one_step(0.9));
    let mut buf = PrioritizedReplay::new(config, PriorityConfig::default()).unwrap();
    let mut log = Log::default();
    log.play(&mut buf, 5, End::Abandoned); // positions 0..=5, transitions 0..=4
    assert_eq!(buf.transitions(), 5);
    log.play(&mut buf, 2, End::Terminated); // positions 6..=8 overwrite 0..=2
    assert_eq!(buf.priority_of(0), None);
    assert_eq!(buf.priority_of(3), None); // its stack needed position 2
    assert_eq!(buf.transitions(), 3); // 4, 6, 7
    assert_eq!(
        buf.update_priorities(&[0, 1, 4], &[1.0, 1.0, 1.0]).unwrap(),
        1
    );
    let config_alpha = buf.priority_config().alpha;
    let p4 = 1.000_001f64.powf(config_alpha);
    assert!((buf.total_priority() - (p4 + 2.0 * 1.0)).abs() < 1e-9);
    let mut rng = Pcg64::seed_from_u64(0);
    let mut batch = Batch::new();
    for _ in 0..200 {
        buf.sample(3, 0, &mut rng, &mut batch).unwrap();
        log.check(&batch, &config, config.n_step);
    }
}

#[test]
fn bad_arguments_are_clear_errors() {
    let good = config(10, 3, NStep::one_step(0.99));
    assert_eq!(
        ReplayBuffer::new(ReplayConfig {
            capacity: 0,
            ..good
        })
        .unwrap_err(),
        ReplayError::ZeroCapacity
    );
    assert_eq!(
        ReplayBuffer::new(ReplayConfig {
            frame_stack: 0,
            ..good
        })
        .unwrap_err(),
        ReplayError::ZeroFrameStack
    );
    assert_eq!(
        ReplayBuffer::new(ReplayConfig {
            capacity: 3,
            ..good
        })
        .unwrap_err(),
        ReplayError::CapacityTooSmall {
            capacity: 3,
            frame_stack: 3
        }
    );
    assert!(matches!(
        PrioritizedReplay::new(
            good,
            PriorityConfig {
                alpha: 2.0,
                ..Default::default()
            }
        ),
        Err(ReplayError::InvalidPriorityConfig { name: "alpha", .. })
    ));

    let mut buf = ReplayBuffer::new(good).unwrap();
    assert_eq!(
        buf.push(0, 0.0, false, false, false, &frame(0, 1)),
        Err(ReplayError::NoEpisode)
    );
    assert_eq!(
        buf.start_episode(&[0; 3]),
        Err(ReplayError::FrameLen {
            expected: 4,
            got: 3
        })
    );
    buf.start_episode(&frame(0, 0)).unwrap();
    assert_eq!(
        buf.push(0, 0.0, false, false, false, &[0; 5]),
        Err(ReplayError::FrameLen {
            expected: 4,
            got: 5
        })
    );
    let mut rng = Pcg64::seed_from_u64(0);
    let mut batch = Batch::new();
    assert_eq!(
        buf.sample(1, &mut rng, &mut batch),
        Err(ReplayError::BatchTooLarge {
            batch: 1,
            available: 0
        })
    );
    buf.push(0, 0.0, true, false, false, &frame(0, 1)).unwrap();
    assert_eq!(
        buf.push(0, 0.0, false, false, false, &frame(0, 2)),
        Err(ReplayError::EpisodeOver)
    );
    assert_eq!(
        buf.sample(0, &mut rng, &mut batch),
        Err(ReplayError::ZeroBatch)
    );
    assert_eq!(
        buf.sample(2, &mut rng, &mut batch),
        Err(ReplayError::BatchTooLarge {
            batch: 2,
            available: 1
        })
    );
    assert_eq!(
        buf.sample_with(1, NStep { n: 0, gamma: 0.9 }, &mut rng, &mut batch),
        Err(ReplayError::ZeroNStep)
    );

    let mut per = hand_made(2);
    assert_eq!(
        per.update_priorities(&[0, 1], &[1.0]),
        Err(ReplayError::LengthMismatch {
            indices: 2,
            td_errors: 1
        })
    );
    assert!(matches!(
        per.update_priorities(&[0, 1], &[1.0, f32::NAN]),
        Err(ReplayError::NonFiniteTdError { position: 1, .. })
    ));
    assert_eq!(per.priority_of(0), Some(1.0), "nothing is set on error");
    assert!(matches!(
        per.sample_with(1, NStep::one_step(0.9), 1.5, &mut rng, &mut batch),
        Err(ReplayError::InvalidPriorityConfig { name: "beta", .. })
    ));
    // Messages say what to do.
    let message = ReplayError::BatchTooLarge {
        batch: 32,
        available: 3,
    }
    .to_string();
    assert!(message.contains("warm-up"), "{message}");
}

#[test]
fn sampling_again_does_not_reallocate_the_batch() {
    let (uniform, _) = filled(200, 60);
    let mut rng = Pcg64::seed_from_u64(0);
    let mut batch = Batch::new();
    uniform.sample(32, &mut rng, &mut batch).unwrap();
    let pointers = (
        batch.obs.as_ptr(),
        batch.next_obs.as_ptr(),
        batch.indices.as_ptr(),
    );
    for _ in 0..10 {
        uniform.sample(32, &mut rng, &mut batch).unwrap();
    }
    assert_eq!(
        pointers,
        (
            batch.obs.as_ptr(),
            batch.next_obs.as_ptr(),
            batch.indices.as_ptr()
        )
    );
}

#[test]
fn sampling_256_stacks_takes_microseconds() {
    let config = ReplayConfig {
        capacity: 100_000,
        frame_len: 147,
        frame_stack: 3,
        n_step: NStep { n: 3, gamma: 0.99 },
    };
    let mut uniform = ReplayBuffer::new(config).unwrap();
    let mut prioritized = PrioritizedReplay::new(config, PriorityConfig::default()).unwrap();
    let f = [7u8; 147];
    for buf in [&mut uniform as &mut dyn Replay, &mut prioritized] {
        for t in 0..120_000 {
            if t % 50 == 0 {
                buf.start_episode(&f).unwrap();
            } else {
                buf.push(1, 1.0, t % 50 == 49, false, false, &f).unwrap();
            }
        }
    }
    let mut rng = Pcg64::seed_from_u64(0);
    let mut batch = Batch::new();
    for buf in [&uniform as &dyn Replay, &prioritized] {
        buf.sample_batch(256, 0, &mut rng, &mut batch).unwrap();
        let rounds = 200;
        let start = std::time::Instant::now();
        for _ in 0..rounds {
            buf.sample_batch(256, 0, &mut rng, &mut batch).unwrap();
        }
        let per_batch = start.elapsed() / rounds;
        println!("batch of 256 x 3 x 147: {per_batch:?}");
        // Microseconds in practice; the bound leaves room for a loaded test machine.
        assert!(
            per_batch < std::time::Duration::from_millis(5),
            "{per_batch:?}"
        );
    }
}

proptest! {
    // Failures are reported, not saved beside the sources.
    #![proptest_config(ProptestConfig {
        cases: 48,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Any ring size, stack, horizon and episode mix: every sample matches the model, and the
    /// count of sampleable transitions is the model's.
    #[test]
    fn every_sample_matches_the_model(
        capacity_extra in 1usize..30,
        k in 1usize..5,
        n in 1usize..5,
        episodes in proptest::collection::vec((0usize..9, 0usize..3), 1..25),
        prioritized in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let n_step = NStep { n, gamma: 0.8 };
        let config = config(k + capacity_extra, k, n_step);
        let mut buf: Box<dyn Replay> = if prioritized {
            Box::new(PrioritizedReplay::new(config, PriorityConfig::default()).unwrap())
        } else {
            Box::new(ReplayBuffer::new(config).unwrap())
        };
        let mut log = Log::default();
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut batch = Batch::new();
        for (len, end) in episodes {
            let end = [End::Terminated, End::Truncated, End::Abandoned][end];
            log.play(buf.as_mut(), len, end);
            let expected = (0..log.frames.len())
                .filter(|&p| log.sampleable(p, config.capacity, k))
                .count();
            prop_assert_eq!(buf.transitions(), expected);
            if expected > 0 {
                buf.sample_batch(expected, 0, &mut rng, &mut batch).unwrap();
                log.check(&batch, &config, n_step);
                let errors: Vec<f32> = batch.indices.iter().map(|&i| (i % 7) as f32).collect();
                buf.update_priorities(&batch.indices, &errors).unwrap();
            }
        }
    }
}
