//! `agir repro higher-generator`: the offline study of HIGhER's instruction generator (thesis
//! Fig. 4.3, bottom). A scripted agent walks to a random object of a FetchAttr room and picks
//! it up; the view before the pickup and a sentence describing the picked object (what a
//! successful episode gives) make a pair. Generators are trained on growing numbers of pairs
//! from the training objects and scored on fresh pairs of training objects (`seen`) and of the
//! 60 held-out ones (`unseen`): the share of sentences naming all four attributes of the
//! object. Thesis: about 20 % at 1,000 pairs, about 70 % at 5,000, unseen close to seen.

use std::path::PathBuf;

use agir_core::seed::episode_seed;
use agir_core::Env;
use agir_grid::envs::fetch_attr::{action, AttributeOrder, Mission, Split, CLAUSES};
use agir_grid::envs::{FetchAttr, FetchAttrConfig, FetchObject};
use agir_learn::higher::generator::{
    train_generator, views_tensor, GeneratorConfig, GeneratorTraining, Pair,
};
use agir_learn::nn::cpu;
use rand::{Rng, SeedableRng};

use crate::error::LabError;
use crate::plot::{self, Colour, Panel, Series};
use crate::summary::Summary;

/// The study, as asked on the command line.
#[derive(Clone, Debug)]
pub struct HigherGenerator {
    /// Dataset sizes, increasing.
    pub pairs: Vec<usize>,
    /// Seeds `0..seeds`.
    pub seeds: u64,
    /// Adam steps per dataset size.
    pub steps: usize,
    /// Pairs per test set (seen and unseen).
    pub test_pairs: usize,
    /// The output directory.
    pub out: PathBuf,
    /// The command line, for the summary.
    pub command: String,
}

/// A pair with the object it describes.
struct Sample {
    pair: Pair,
    object: FetchObject,
}

/// Pairs from `count` scripted episodes of a room of `split`, seeded by `seed` and `stream`.
fn collect(split: Split, count: usize, seed: u64, stream: u64) -> Result<Vec<Sample>, LabError> {
    let mut env = FetchAttr::new(FetchAttrConfig {
        split,
        ..FetchAttrConfig::default()
    })
    .map_err(|e| LabError::Config(e.to_string()))?;
    let image = env
        .observation_space()
        .part("image")
        .cloned()
        .ok_or_else(|| LabError::Run("FetchAttr has no image part".into()))?;
    let mut obs = vec![0u8; env.observation_space().len()];
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ (stream << 40));
    let mut out = Vec::with_capacity(count);
    let mut episode = 0u64;
    while out.len() < count {
        env.reset(episode_seed(seed, stream, episode), &mut obs);
        episode += 1;
        let objects: Vec<_> = env.objects().collect();
        let (cell, object) = objects[rng.random_range(0..objects.len())];
        let Some(plan) = env.plan_to_face(cell) else {
            continue;
        };
        let mut ok = true;
        for a in plan {
            if env
                .step(&a, &mut obs)
                .map_err(|e| LabError::Run(e.to_string()))?
                .done()
            {
                ok = false;
                break;
            }
        }
        if !ok {
            continue;
        }
        let view = image.of(&obs).to_vec();
        let st = env
            .step(&action::PICKUP, &mut obs)
            .map_err(|e| LabError::Run(e.to_string()))?;
        if !st.terminated || env.picked() != Some(object) {
            continue;
        }
        let clause = rng.random_range(0..CLAUSES.len());
        let mut order = [0usize, 1, 2];
        for k in (1..3).rev() {
            order.swap(k, rng.random_range(0..=k));
        }
        let mission = Mission::describe(object, clause, AttributeOrder::Shuffled, order);
        out.push(Sample {
            pair: Pair {
                view,
                sentence: mission.tokens.iter().map(|&t| u32::from(t)).collect(),
            },
            object,
        });
    }
    Ok(out)
}

/// The four attribute tokens of `o` in FetchAttr's vocabulary.
fn attribute_tokens(o: FetchObject) -> [u32; 4] {
    [
        7 + u32::from(o.colour),
        15 + u32::from(o.shade),
        20 + u32::from(o.size),
        13 + u32::from(o.kind.index() - 5),
    ]
}

/// The share of `samples` whose greedy sentence names all four attributes of their object.
fn accuracy(
    g: &agir_learn::higher::generator::InstructionGenerator,
    cfg: &GeneratorConfig,
    samples: &[Sample],
) -> f64 {
    let device = cpu(false);
    let mut hits = 0;
    for chunk in samples.chunks(256) {
        let views: Vec<&[u8]> = chunk.iter().map(|s| s.pair.view.as_slice()).collect();
        let out = g.generate(views_tensor(&views, cfg.channels, cfg.view, &device));
        hits += chunk
            .iter()
            .zip(&out)
            .filter(|(s, words)| attribute_tokens(s.object).iter().all(|t| words.contains(t)))
            .count();
    }
    hits as f64 / samples.len().max(1) as f64
}

impl HigherGenerator {
    /// Checks the options, saying what is wrong.
    pub fn validate(&self) -> Result<(), LabError> {
        super::seeds(self.seeds)?;
        if self.pairs.is_empty() || self.pairs.contains(&0) {
            return Err(LabError::Config(
                "--pairs must list dataset sizes of at least 1, e.g. 200,500,1000".into(),
            ));
        }
        if self.pairs.windows(2).any(|w| w[0] >= w[1]) {
            return Err(LabError::Config(format!(
                "--pairs must increase, got {:?}",
                self.pairs
            )));
        }
        if let Some(&m) = self.pairs.last().filter(|&&m| m > 1_000_000) {
            return Err(LabError::Config(format!(
                "--pairs goes up to 1000000 (each pair is a scripted episode), got {m}"
            )));
        }
        if self.steps == 0 || self.test_pairs == 0 {
            return Err(LabError::Config(
                "--steps and --test-pairs must be at least 1".into(),
            ));
        }
        Ok(())
    }

    /// Runs the study into `out`: `summary.json` (methods `seen` and `unseen`, a metric
    /// `accuracy_at_N` per dataset size) and `fig-4.3-generator.png`. Returns the lines to print.
    pub fn run(&self) -> Result<Vec<String>, LabError> {
        self.validate()?;
        let _lock = crate::run_dir::DirLock::acquire(&self.out)?;
        let cfg = GeneratorConfig::default();
        let seeds = super::seeds(self.seeds)?;
        let largest = *self.pairs.last().unwrap_or(&0);
        // accuracy[seen/unseen][size][seed]
        let mut acc = vec![vec![Vec::new(); self.pairs.len()]; 2];
        for &seed in &seeds {
            let train = collect(Split::Train, largest, seed, 0)?;
            let seen = collect(Split::Train, self.test_pairs, seed, 1)?;
            let unseen = collect(Split::Test, self.test_pairs, seed, 2)?;
            for (k, &n) in self.pairs.iter().enumerate() {
                let pairs: Vec<Pair> = train[..n].iter().map(|s| s.pair.clone()).collect();
                let t = GeneratorTraining {
                    steps: self.steps,
                    batch: 128,
                    lr: 3e-4,
                    seed: seed.wrapping_mul(1_000_003).wrapping_add(n as u64),
                };
                let g =
                    train_generator(&cfg, &pairs, &t).map_err(|e| LabError::Run(e.to_string()))?;
                let g = g.without_autodiff();
                acc[0][k].push(accuracy(&g, &cfg, &seen));
                acc[1][k].push(accuracy(&g, &cfg, &unseen));
                eprintln!(
                    "seed {seed}, {n} pairs: seen {:.3}, unseen {:.3}",
                    acc[0][k][acc[0][k].len() - 1],
                    acc[1][k][acc[1][k].len() - 1]
                );
            }
        }
        let mut summary = Summary::new(
            "higher-generator",
            "offline",
            seeds,
            0,
            self.command.clone(),
        );
        for (m, method) in ["seen", "unseen"].iter().enumerate() {
            for (k, &n) in self.pairs.iter().enumerate() {
                summary.insert_per_seed(method, &format!("accuracy_at_{n}"), &acc[m][k])?;
            }
        }
        let path = summary.write(self.out.join("summary.json"))?;
        let x: Vec<f64> = self.pairs.iter().map(|&n| n as f64).collect();
        let series = ["seen", "unseen"]
            .iter()
            .enumerate()
            .map(|(m, label)| {
                let (mean, std): (Vec<f64>, Vec<f64>) =
                    acc[m].iter().map(|v| crate::summary::mean_std(v)).unzip();
                Series::new(
                    format!("{label} instructions"),
                    x.clone(),
                    mean,
                    std,
                    Colour::palette(m),
                )
            })
            .collect();
        let panel = Panel::curves(
            "HIGhER generator: all four attributes named (Fig. 4.3)",
            "training pairs",
            "accuracy",
            series,
        )
        .with_y_range(0.0, 1.0);
        let fig = self.out.join("fig-4.3-generator.png");
        plot::panels(&fig, &[panel])?;
        let mut lines = vec![format!("wrote {} and {}", path.display(), fig.display())];
        for (k, &n) in self.pairs.iter().enumerate() {
            let (s, _) = crate::summary::mean_std(&acc[0][k]);
            let (u, _) = crate::summary::mean_std(&acc[1][k]);
            lines.push(format!("{n:>7} pairs: seen {s:.3}, unseen {u:.3}"));
        }
        Ok(lines)
    }
}
