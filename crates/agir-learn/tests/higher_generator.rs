//! HIGhER's instruction generator learns a small synthetic dataset: the view shows one object in
//! front of the agent, the sentence names its colour, size, shade and type. Accuracy (every
//! attribute of the object in the greedy sentence) must rise far above chance, on objects seen
//! in training and on held-out combinations of attributes seen separately.

use agir_learn::higher::generator::{GeneratorConfig, GeneratorError, InstructionGenerator};
use agir_learn::nn::{cpu, seeded};
use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Int, Tensor, TensorData};

/// (type 0..2, colour 0..6, shade 0..5, size 0..5)
type Obj = (u32, u32, u32, u32);

fn views(objs: &[Obj], dev: &Device) -> Tensor<4> {
    let mut v = vec![0.0f32; objs.len() * 4 * 49];
    for (b, &(k, c, s, z)) in objs.iter().enumerate() {
        for x in 0..7 {
            for y in 0..7 {
                v[b * 196 + x * 7 + y] = 1.0; // empty: type 1
            }
        }
        // The cell in front of the agent: [x = 3][y = 5], channels-first.
        let cell = 3 * 7 + 5;
        let codes = [5.0 + k as f32, c as f32, s as f32, z as f32];
        for (ch, code) in codes.iter().enumerate() {
            v[b * 196 + ch * 49 + cell] = *code;
        }
    }
    Tensor::from_data(TensorData::new(v, [objs.len(), 4, 7, 7]), dev)
}

/// `BEG get a colour size shade noun END PAD PAD` in FetchAttr's token ids.
fn sentence(&(k, c, s, z): &Obj) -> Vec<i64> {
    let mut t = vec![
        25,
        1,
        2,
        7 + c as i64,
        20 + z as i64,
        15 + s as i64,
        13 + k as i64,
        26,
    ];
    t.resize(10, 0);
    t
}

fn words(o: &Obj) -> [u32; 4] {
    let (k, c, s, z) = *o;
    [7 + c, 20 + z, 15 + s, 13 + k]
}

fn accuracy(g: &InstructionGenerator, objs: &[Obj], dev: &Device) -> f64 {
    let out = g.generate(views(objs, dev));
    let hits = objs
        .iter()
        .zip(&out)
        .filter(|(o, s)| words(o).iter().all(|w| s.contains(w)))
        .count();
    hits as f64 / objs.len() as f64
}

#[test]
fn the_generator_learns_to_describe_objects_it_sees() {
    let all: Vec<Obj> = (0..2)
        .flat_map(|k| {
            (0..6).flat_map(move |c| (0..5).flat_map(move |s| (0..5).map(move |z| (k, c, s, z))))
        })
        .collect();
    // A fifth of the objects is held out, by a rule that cuts across every attribute: each
    // value of each attribute occurs in training, only these combinations do not.
    let (held, train): (Vec<Obj>, Vec<Obj>) = all
        .iter()
        .partition(|&&(k, c, s, z)| (k + c + s + z) % 5 == 0);
    let cfg = GeneratorConfig {
        embed: 16,
        hidden: 64,
        mlp: 64,
        dropout: 0.1,
        ..GeneratorConfig::default()
    };
    let dev = cpu(true);
    let mut g = seeded(4, |d| cfg.init(d)).unwrap();
    let plain = cpu(false);
    let before = accuracy(&g.valid(), &held, &plain);
    let mut optim = AdamConfig::new().init();
    let mut dropout = <rand_pcg::Pcg64Mcg as rand::SeedableRng>::seed_from_u64(4);
    for step in 0..900usize {
        // 37 is prime to 240: a permutation of the training objects, batch after batch.
        let batch: Vec<Obj> = (0..32)
            .map(|i| train[((step * 32 + i) * 37) % train.len()])
            .collect();
        let toks: Vec<i64> = batch.iter().flat_map(sentence).collect();
        let toks = Tensor::<2, Int>::from_data(TensorData::new(toks, [32, 10]), &dev);
        let loss = g.loss(views(&batch, &dev), toks, Some(&mut dropout));
        let grads = GradientsParams::from_grads(loss.backward(), &g);
        g = optim.step(3e-3, g, grads);
    }
    let g = g.valid();
    let seen = accuracy(&g, &train, &plain);
    let unseen = accuracy(&g, &held, &plain);
    eprintln!("generator accuracy: before {before:.3}, seen {seen:.3}, unseen {unseen:.3}");
    // Chance of naming all four attributes by luck is about 1 / 300.
    assert!(before < 0.05);
    assert!(seen > 0.5, "seen {seen}");
    assert!(unseen > 0.3, "unseen {unseen}");
}

#[test]
fn bad_settings_are_refused() {
    let dev = cpu(false);
    let bad = GeneratorConfig {
        dropout: 1.0,
        ..GeneratorConfig::default()
    };
    assert_eq!(bad.init(&dev).err(), Some(GeneratorError::Dropout(1.0)));
    let bad = GeneratorConfig {
        view: 5,
        ..GeneratorConfig::default()
    };
    assert!(bad
        .init(&dev)
        .err()
        .unwrap()
        .to_string()
        .contains("at least 7"));
    let bad = GeneratorConfig {
        beg: 40,
        ..GeneratorConfig::default()
    };
    assert!(matches!(bad.init(&dev), Err(GeneratorError::Token(27))));
}
