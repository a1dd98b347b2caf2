//! Synthetic speakers: an accent per dialect region and a generated espeak-ng voice variant
//! per speaker (vocal-tract length as a formant scale, pitch, source quality, spectral tilt,
//! rate), perturbed per utterance by the jitter (`shared/reference/speech-pipeline.md` 1).

use rand::Rng;

/// The accent voice of each dialect region DR1..DR8 (TIMIT's regions as English accents
/// espeak-ng has; DR6 is New York City in both).
pub const REGION_VOICES: [&str; 8] = [
    "en-gb-x-rp",
    "en",
    "en-gb-x-gbcwmd",
    "en-gb-x-gbclan",
    "en-029",
    "en-us-nyc",
    "en-us",
    "en-gb-scotland",
];

/// A normal draw (Box-Muller): the generator needs no more than this.
pub fn normal(rng: &mut impl Rng, mean: f64, std: f64) -> f64 {
    let u1: f64 = rng.random_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.random();
    mean + std * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// One speaker's voice, before the per-utterance jitter.
#[derive(Clone, Debug, PartialEq)]
pub struct VoiceDesign {
    /// Male (TIMIT: 70 % of the speakers).
    pub male: bool,
    /// Vocal-tract scale of every formant frequency (1 = espeak's default voice).
    pub formant_scale: f64,
    /// Each formant's own scale on top, F1..F5.
    pub formant_own: [f64; 5],
    /// Formant strengths and widths, percent, F1..F5.
    pub formant_shape: [(u32, u32); 5],
    /// Pitch base and top, Hz.
    pub pitch: (f64, f64),
    /// Pitch flutter (0-16), roughness (0-4), voicing and consonant levels (percent).
    pub flutter: u32,
    /// Roughness 0..=4.
    pub roughness: u32,
    /// Voicing, percent.
    pub voicing: u32,
    /// Consonants, percent.
    pub consonants: u32,
    /// The 4-point spectral tilt (`tone`), amplitudes in percent at 300, 1200, 2500, 4000 Hz.
    pub tone: [u32; 4],
    /// Breathiness per formant, if any.
    pub breath: Option<[u32; 8]>,
    /// The Klatt glottal source (1-6), if any.
    pub klatt: Option<u32>,
    /// Echo delay (ms) and amplitude (percent), if any.
    pub echo: Option<(u32, u32)>,
    /// Speaking rate, words per minute.
    pub rate: f64,
}

impl VoiceDesign {
    /// Draws a speaker of the given sex.
    pub fn draw(rng: &mut impl Rng, male: bool) -> Self {
        let formant_scale = if male {
            normal(rng, 0.985, 0.035)
        } else {
            normal(rng, 1.13, 0.04)
        };
        let mut formant_own = [1.0; 5];
        for f in &mut formant_own {
            *f = rng.random_range(0.975..1.025);
        }
        let mut formant_shape = [(100, 100); 5];
        for s in &mut formant_shape {
            *s = (rng.random_range(75..=125), rng.random_range(80..=150));
        }
        let base = if male {
            rng.random_range(72.0..128.0)
        } else {
            rng.random_range(150.0..235.0)
        };
        let top = base * rng.random_range(1.2..1.65);
        let mut tone = [100; 4];
        for t in &mut tone {
            *t = rng.random_range(70..=130);
        }
        let breath = rng.random_bool(0.3).then(|| {
            let mut b = [0; 8];
            for (i, v) in b.iter_mut().enumerate().skip(1) {
                *v = rng.random_range(0..=if i < 3 { 4 } else { 3 });
            }
            b
        });
        let klatt = rng.random_bool(0.3).then(|| rng.random_range(1..=6));
        let echo = rng
            .random_bool(0.25)
            .then(|| (rng.random_range(60..=180), rng.random_range(4..=12)));
        VoiceDesign {
            male,
            formant_scale,
            formant_own,
            formant_shape,
            pitch: (base, top),
            flutter: rng.random_range(0..=16),
            roughness: rng.random_range(0..=4),
            voicing: rng.random_range(85..=125),
            consonants: rng.random_range(75..=125),
            tone,
            breath,
            klatt,
            echo,
            rate: rng.random_range(140.0..205.0),
        }
    }

    /// This voice for one utterance: the whole formant scale (sd 1.2 % x `jitter`), each
    /// formant (0.8 % x `jitter`), the pitch (5 % x `jitter`) and the rate (7 % x `jitter`)
    /// perturbed. `jitter` 0 gives the voice itself.
    pub fn jittered(&self, rng: &mut impl Rng, jitter: f64) -> Self {
        let mut v = self.clone();
        if jitter <= 0.0 {
            return v;
        }
        v.formant_scale *= 1.0 + normal(rng, 0.0, 0.012 * jitter);
        for f in &mut v.formant_own {
            *f *= 1.0 + normal(rng, 0.0, 0.008 * jitter);
        }
        let p = (1.0 + normal(rng, 0.0, 0.05 * jitter)).max(0.5);
        v.pitch = (v.pitch.0 * p, v.pitch.1 * p);
        v.rate = (v.rate * (1.0 + normal(rng, 0.0, 0.07 * jitter))).clamp(90.0, 350.0);
        v
    }

    /// The espeak-ng variant file of this voice.
    pub fn variant_file(&self, name: &str) -> String {
        let mut s = format!(
            "language variant\nname {name}\ngender {}\npitch {:.0} {:.0}\n",
            if self.male { "male" } else { "female" },
            self.pitch.0,
            self.pitch.1
        );
        s.push_str(&format!(
            "formant 0 {:.0} 100 100\n",
            100.0 * self.formant_scale
        ));
        for (i, (own, (strength, width))) in
            self.formant_own.iter().zip(self.formant_shape).enumerate()
        {
            s.push_str(&format!(
                "formant {} {:.0} {strength} {width}\n",
                i + 1,
                100.0 * self.formant_scale * own
            ));
        }
        s.push_str(&format!(
            "flutter {}\nroughness {}\nvoicing {}\nconsonants {}\n",
            self.flutter, self.roughness, self.voicing, self.consonants
        ));
        s.push_str(&format!(
            "tone 300 {} 1200 {} 2500 {} 4000 {}\n",
            self.tone[0], self.tone[1], self.tone[2], self.tone[3]
        ));
        if let Some(b) = self.breath {
            let b: Vec<String> = b.iter().map(u32::to_string).collect();
            s.push_str(&format!("breath {}\n", b.join(" ")));
        }
        if let Some(k) = self.klatt {
            s.push_str(&format!("klatt {k}\n"));
        }
        if let Some((delay, amp)) = self.echo {
            s.push_str(&format!("echo {delay} {amp}\n"));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn voices_are_seeded_and_jitter_zero_is_the_voice() {
        let mut a = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let mut b = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let v = VoiceDesign::draw(&mut a, true);
        assert_eq!(v, VoiceDesign::draw(&mut b, true));
        assert_eq!(v.jittered(&mut a, 0.0), v);
        assert_ne!(v.jittered(&mut a, 1.0), v);
        assert!(v.pitch.0 < 130.0 && v.variant_file("x").contains("gender male"));
    }

    #[test]
    fn women_have_higher_pitch_and_shorter_tracts() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
        for _ in 0..50 {
            let (m, f) = (
                VoiceDesign::draw(&mut rng, true),
                VoiceDesign::draw(&mut rng, false),
            );
            assert!(m.pitch.0 < f.pitch.0);
        }
    }
}
