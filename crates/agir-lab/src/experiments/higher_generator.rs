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
use agir_grid::envs::fetch_attr::{
    action, AttributeOrder, Mission, Split, BEG, CLAUSES, END, PAD, VOCABULARY,
};
use agir_grid::envs::{FetchAttr, FetchAttrConfig, FetchObject};
use agir_learn::higher::generator::{
    train_generator, views_tensor, GeneratorConfig, GeneratorTraining, Pair,
};
use agir_learn::higher::generator_schedule::PositivePair;
use agir_learn::higher::{language, LanguageProbe};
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
    let env = FetchAttr::new(FetchAttrConfig {
        split,
        ..FetchAttrConfig::default()
    })
    .map_err(|e| LabError::Config(e.to_string()))?;
    collect_in(env, count, seed, stream)
}

/// A probe of `count` goals for the generator of a HIGhER run: scripted pickups in `env` (the
/// run's room on its held-out split), each view with its instruction and its object's four
/// attribute tokens, and the words to score sentences with.
pub fn heldout_probe(env: FetchAttr, count: usize, seed: u64) -> Result<LanguageProbe, LabError> {
    let pairs = collect_in(env, count, seed, 3)?
        .into_iter()
        .map(|s| PositivePair {
            view: s.pair.view,
            sentence: s.pair.sentence.iter().map(|&t| t as u8).collect(),
            words: attribute_tokens(s.object).map(|t| t as u8),
        })
        .collect();
    Ok(LanguageProbe {
        pairs,
        vocabulary: VOCABULARY.iter().map(|w| (*w).to_string()).collect(),
        attributes: attribute_vocabulary()
            .iter()
            .map(|w| (*w).to_string())
            .collect(),
    })
}

/// Pairs from `count` scripted episodes of `env`, seeded by `seed` and `stream`.
fn collect_in(
    mut env: FetchAttr,
    count: usize,
    seed: u64,
    stream: u64,
) -> Result<Vec<Sample>, LabError> {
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

/// The words of a sentence's tokens (start, end and padding left out).
fn words(tokens: &[u32]) -> Vec<&'static str> {
    tokens
        .iter()
        .filter(|&&t| t != u32::from(BEG) && t != u32::from(END) && t != u32::from(PAD))
        .filter_map(|&t| VOCABULARY.get(t as usize).copied())
        .collect()
}

/// The attribute words of FetchAttr's vocabulary (colours, types, shades, sizes).
fn attribute_vocabulary() -> &'static [&'static str] {
    &VOCABULARY[7..25]
}

/// The four attribute words of `o`.
fn attribute_words(o: FetchObject) -> Vec<&'static str> {
    attribute_tokens(o)
        .iter()
        .map(|&t| VOCABULARY[t as usize])
        .collect()
}

/// What a generator says on a test set: its greedy sentence for each sample.
fn generate_all(
    g: &agir_learn::higher::generator::InstructionGenerator,
    cfg: &GeneratorConfig,
    samples: &[Sample],
) -> Vec<Vec<u32>> {
    let device = cpu(false);
    let mut out = Vec::with_capacity(samples.len());
    for chunk in samples.chunks(256) {
        let views: Vec<&[u8]> = chunk.iter().map(|s| s.pair.view.as_slice()).collect();
        out.extend(g.generate(views_tensor(&views, cfg.channels, cfg.view, &device)));
    }
    out
}

/// The share of `samples` whose sentence in `generated` names all four attributes of their
/// object.
fn accuracy(samples: &[Sample], generated: &[Vec<u32>]) -> f64 {
    let hits = samples
        .iter()
        .zip(generated)
        .filter(|(s, words)| attribute_tokens(s.object).iter().all(|t| words.contains(t)))
        .count();
    hits as f64 / samples.len().max(1) as f64
}

/// Thesis 4.6.5 on a test set: mean attribute fidelity, irrelevant words and repeated
/// attributes of the generated sentences.
fn language(samples: &[Sample], generated: &[Vec<u32>]) -> [f64; 3] {
    let mut sums = [0.0; 3];
    for (s, g) in samples.iter().zip(generated) {
        let sentence = words(g);
        let target = attribute_words(s.object);
        sums[0] += language::attribute_fidelity(&sentence, &target) as f64;
        sums[1] += language::irrelevant_words(&sentence, &target, attribute_vocabulary()) as f64;
        sums[2] += language::repeated_attributes(&sentence, attribute_vocabulary()) as f64;
    }
    sums.map(|x| x / samples.len().max(1) as f64)
}

/// The n-gram scores (n = 1..=4) of Fig. 4.7 on a test set: the generated sentences, the
/// randomized ground truth (the upper bound) and random attributes (the lower bound), each
/// against the true sentence.
fn ngram_scores(samples: &[Sample], generated: &[Vec<u32>], seed: u64) -> [[f64; 4]; 3] {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ 0x4E67_7261);
    let mut sums = [[0.0; 4]; 3];
    let mut counts = [[0usize; 4]; 3];
    let all: Vec<FetchObject> = FetchObject::all().collect();
    for (s, g) in samples.iter().zip(generated) {
        let truth = words(&s.pair.sentence);
        let clause = rng.random_range(0..CLAUSES.len());
        let mut order = [0usize, 1, 2];
        for k in (1..3).rev() {
            order.swap(k, rng.random_range(0..=k));
        }
        let mut clause_words: Vec<&str> = CLAUSES[clause].split(' ').collect();
        clause_words.push("a");
        let randomized = language::randomized_truth(&truth, &clause_words, &order);
        let other = all[rng.random_range(0..all.len())];
        let random = Mission::describe(other, clause, AttributeOrder::Shuffled, order);
        let random: Vec<u32> = random.tokens.iter().map(|&t| u32::from(t)).collect();
        let candidates = [words(g), randomized, words(&random)];
        for (c, sentence) in candidates.iter().enumerate() {
            for n in 1..=4 {
                if let Some(v) = language::ngram_score(sentence, &truth, n) {
                    sums[c][n - 1] += v;
                    counts[c][n - 1] += 1;
                }
            }
        }
    }
    let mut out = [[0.0; 4]; 3];
    for ((o, s), k) in out.iter_mut().zip(&sums).zip(&counts) {
        for ((o, s), k) in o.iter_mut().zip(s).zip(k) {
            *o = s / (*k).max(1) as f64;
        }
    }
    out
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
        // language[metric][size][seed] on unseen objects: fidelity, irrelevant, repeated.
        let mut lang = vec![vec![Vec::new(); self.pairs.len()]; 3];
        // ngram[candidate][n][seed] at the largest size.
        let mut ngram = vec![vec![Vec::new(); 4]; 3];
        // Table 4.2: (size, truth, generated) for the first unseen samples of the first seed.
        let mut examples: Vec<(usize, String, String)> = Vec::new();
        for &seed in &seeds {
            eprintln!(
                "[higher-generator] seed {seed}: collecting {largest} pairs with the scripted agent, \
                 {} seen and {} unseen test pairs...",
                self.test_pairs, self.test_pairs
            );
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
                let on_seen = generate_all(&g, &cfg, &seen);
                let on_unseen = generate_all(&g, &cfg, &unseen);
                acc[0][k].push(accuracy(&seen, &on_seen));
                acc[1][k].push(accuracy(&unseen, &on_unseen));
                for (m, v) in language(&unseen, &on_unseen).iter().enumerate() {
                    lang[m][k].push(*v);
                }
                if k + 1 == self.pairs.len() {
                    let scores = ngram_scores(&unseen, &on_unseen, seed);
                    for (c, row) in scores.iter().enumerate() {
                        for (n, v) in row.iter().enumerate() {
                            ngram[c][n].push(*v);
                        }
                    }
                }
                if seed == seeds[0] {
                    for (s, g) in unseen.iter().zip(&on_unseen).take(2) {
                        examples.push((n, words(&s.pair.sentence).join(" "), words(g).join(" ")));
                    }
                }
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
        for (k, &n) in self.pairs.iter().enumerate() {
            for (m, name) in ["fidelity", "irrelevant_words", "repeated_attributes"]
                .iter()
                .enumerate()
            {
                summary.insert_per_seed("unseen", &format!("{name}_at_{n}"), &lang[m][k])?;
            }
        }
        let candidates = [
            "ngram_generated",
            "ngram_randomized_truth",
            "ngram_random_attributes",
        ];
        for (c, method) in candidates.iter().enumerate() {
            for (n, per_seed) in ngram[c].iter().enumerate() {
                summary.insert_per_seed(method, &format!("ngram_{}", n + 1), per_seed)?;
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
        // Fig. 4.7: the n-gram scores at the largest dataset, with their bounds.
        let largest_n = self.pairs[self.pairs.len() - 1];
        let labels = [
            format!("generator ({largest_n} pairs)"),
            "randomized ground truth".to_string(),
            "random attributes".to_string(),
        ];
        let series = labels
            .iter()
            .enumerate()
            .map(|(c, label)| {
                let (mean, std): (Vec<f64>, Vec<f64>) =
                    ngram[c].iter().map(|v| crate::summary::mean_std(v)).unzip();
                Series::new(
                    label.clone(),
                    vec![1.0, 2.0, 3.0, 4.0],
                    mean,
                    std,
                    Colour::palette(c),
                )
            })
            .collect();
        let fig47 = self.out.join("fig-4.7.png");
        plot::panels(
            &fig47,
            &[Panel::curves(
                "n-gram score on held-out objects (Fig. 4.7)",
                "n",
                "share of the truth's n-grams",
                series,
            )
            .with_y_range(0.0, 1.0)],
        )?;
        let mut table = String::from(
            "# Generated against true instructions on held-out objects (thesis Table 4.2)\n\n\
             | pairs | true instruction | generated |\n|---|---|---|\n",
        );
        for (n, truth, generated) in &examples {
            table.push_str(&format!("| {n} | {truth} | {generated} |\n"));
        }
        let table_path = self.out.join("table-4.2.md");
        crate::run_dir::write_atomic(&table_path, table.as_bytes())?;
        let mut lines = vec![format!(
            "wrote {}, {}, {} and {}",
            path.display(),
            fig.display(),
            fig47.display(),
            table_path.display()
        )];
        for (k, &n) in self.pairs.iter().enumerate() {
            let (s, _) = crate::summary::mean_std(&acc[0][k]);
            let (u, _) = crate::summary::mean_std(&acc[1][k]);
            lines.push(format!("{n:>7} pairs: seen {s:.3}, unseen {u:.3}"));
        }
        Ok(lines)
    }
}
