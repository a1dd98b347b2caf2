//! Linear discriminant analysis: the projection that maximises between-speaker scatter over
//! within-speaker scatter (Fisher), as Kaldi's x-vector recipe reduces its embeddings before
//! scoring. Deterministic: no random initialisation, only two symmetric eigendecompositions.
//!
//! With `S_w` the within-class and `S_b` the between-class scatter, `S_w` is shrunk toward a
//! multiple of the identity (a few hundred samples of a 230-d statistic leave it
//! ill-conditioned), whitened (`W = U diag(1/sqrt(l))`), and the leading eigenvectors of
//! `W^T S_b W` give the directions; a sample maps to `P^T (x - mean)`.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::{Deserialize, Serialize};

use crate::error::{Result, SpeechError};

/// A fitted projection.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lda {
    /// Input dimension.
    pub input_dim: usize,
    /// Output dimension.
    pub output_dim: usize,
    /// The global mean subtracted first.
    pub mean: Vec<f64>,
    /// `output_dim x input_dim`, row-major: row k is the k-th discriminant direction.
    pub projection: Vec<f64>,
}

/// Sorted (descending) eigenpairs of a symmetric matrix, with a deterministic sign: each
/// vector's largest-magnitude entry is positive.
fn eigen_sorted(m: DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let n = m.nrows();
    let e = SymmetricEigen::new(m);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
    let values = order.iter().map(|&i| e.eigenvalues[i]).collect();
    let mut vectors = DMatrix::zeros(n, n);
    for (k, &i) in order.iter().enumerate() {
        let mut v = e.eigenvectors.column(i).into_owned();
        let big = v
            .iter()
            .copied()
            .fold(0.0f64, |m, x| if x.abs() > m.abs() { x } else { m });
        if big < 0.0 {
            v = -v;
        }
        vectors.set_column(k, &v);
    }
    (values, vectors)
}

impl Lda {
    /// Fits the projection to `output_dim` dimensions on `samples` labelled by `classes`
    /// (any ids), shrinking the within-class scatter by `shrinkage` (0..1).
    pub fn fit(
        samples: &[Vec<f64>],
        classes: &[usize],
        output_dim: usize,
        shrinkage: f64,
    ) -> Result<Lda> {
        let invalid = |m: String| Err(SpeechError::Invalid(m));
        if samples.len() != classes.len() || samples.is_empty() {
            return invalid(format!(
                "LDA: {} samples and {} labels: need as many of each, at least one",
                samples.len(),
                classes.len()
            ));
        }
        let d = samples[0].len();
        if samples.iter().any(|s| s.len() != d) || d == 0 {
            return invalid("LDA: samples of different lengths".into());
        }
        let mut ids: Vec<usize> = classes.to_vec();
        ids.sort_unstable();
        ids.dedup();
        let max_dim = d.min(ids.len().saturating_sub(1));
        if output_dim == 0 || output_dim > max_dim {
            return invalid(format!(
                "LDA to {output_dim} dimensions: at most min(input dim {d}, classes - 1 = {}) \
                 is possible",
                ids.len().saturating_sub(1)
            ));
        }
        if !(0.0..1.0).contains(&shrinkage) {
            return invalid(format!("LDA shrinkage {shrinkage} must be in [0, 1)"));
        }
        let n = samples.len() as f64;
        let mut mean = DVector::zeros(d);
        for s in samples {
            mean += DVector::from_column_slice(s);
        }
        mean /= n;
        let mut class_sum = vec![DVector::<f64>::zeros(d); ids.len()];
        let mut class_n = vec![0usize; ids.len()];
        let index = |c: usize| ids.binary_search(&c).expect("every label is in ids");
        for (s, &c) in samples.iter().zip(classes) {
            let i = index(c);
            class_sum[i] += DVector::from_column_slice(s);
            class_n[i] += 1;
        }
        let class_mean: Vec<DVector<f64>> = class_sum
            .iter()
            .zip(&class_n)
            .map(|(s, &k)| s / k as f64)
            .collect();
        let mut within = DMatrix::<f64>::zeros(d, d);
        for (s, &c) in samples.iter().zip(classes) {
            let x = DVector::from_column_slice(s) - &class_mean[index(c)];
            within.ger(1.0 / n, &x, &x, 1.0);
        }
        let mut between = DMatrix::<f64>::zeros(d, d);
        for (m, &k) in class_mean.iter().zip(&class_n) {
            let x = m - &mean;
            between.ger(k as f64 / n, &x, &x, 1.0);
        }
        let scale = within.trace() / d as f64;
        within *= 1.0 - shrinkage;
        for i in 0..d {
            within[(i, i)] += shrinkage * scale + 1e-12 * scale.max(1e-300);
        }
        let (l, u) = eigen_sorted(within);
        let mut whiten = u;
        for (j, lj) in l.iter().enumerate() {
            let f = 1.0 / lj.max(1e-300).sqrt();
            whiten.column_mut(j).scale_mut(f);
        }
        let b = whiten.transpose() * &between * &whiten;
        let b = (&b + b.transpose()) * 0.5;
        let (_, v) = eigen_sorted(b);
        let p = whiten * v.columns(0, output_dim); // d x k
                                                   // nalgebra is column-major: gather the k x d projection row by row.
        let pt = p.transpose();
        let mut row_major = Vec::with_capacity(output_dim * d);
        for r in 0..output_dim {
            for c in 0..d {
                row_major.push(pt[(r, c)]);
            }
        }
        Ok(Lda {
            input_dim: d,
            output_dim,
            mean: mean.iter().copied().collect(),
            projection: row_major,
        })
    }

    /// Projects one sample.
    pub fn transform(&self, x: &[f64]) -> Vec<f64> {
        debug_assert_eq!(x.len(), self.input_dim);
        let centred: Vec<f64> = x.iter().zip(&self.mean).map(|(a, m)| a - m).collect();
        self.projection
            .chunks_exact(self.input_dim)
            .map(|row| row.iter().zip(&centred).map(|(a, b)| a * b).sum())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Gaussian classes that differ only along the first two of `d` axes, with a large
    /// nuisance variance along the others.
    fn classes(rng: &mut impl Rng, d: usize, per_class: usize) -> (Vec<Vec<f64>>, Vec<usize>) {
        let centres = [(0.0, 0.0), (4.0, 0.0), (0.0, 4.0), (4.0, 4.0)];
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for (c, &(a, b)) in centres.iter().enumerate() {
            for _ in 0..per_class {
                let mut x: Vec<f64> = (0..d)
                    .map(|_| crate::synth::voice::normal(rng, 0.0, 10.0))
                    .collect();
                x[0] = a + crate::synth::voice::normal(rng, 0.0, 0.5);
                x[1] = b + crate::synth::voice::normal(rng, 0.0, 0.5);
                xs.push(x);
                ys.push(c * 7 + 3);
            }
        }
        (xs, ys)
    }

    fn nearest_centroid_accuracy(lda: &Lda, xs: &[Vec<f64>], ys: &[usize]) -> f64 {
        let z: Vec<Vec<f64>> = xs.iter().map(|x| lda.transform(x)).collect();
        let labels: Vec<usize> = {
            let mut l = ys.to_vec();
            l.sort_unstable();
            l.dedup();
            l
        };
        let centroid = |c: usize| -> Vec<f64> {
            let members: Vec<&Vec<f64>> = z
                .iter()
                .zip(ys)
                .filter(|(_, &y)| y == c)
                .map(|(v, _)| v)
                .collect();
            (0..lda.output_dim)
                .map(|k| members.iter().map(|v| v[k]).sum::<f64>() / members.len() as f64)
                .collect()
        };
        let cents: Vec<Vec<f64>> = labels.iter().map(|&c| centroid(c)).collect();
        let hits = z
            .iter()
            .zip(ys)
            .filter(|(v, &y)| {
                let best = cents
                    .iter()
                    .enumerate()
                    .map(|(i, c)| {
                        (
                            i,
                            c.iter()
                                .zip(v.iter())
                                .map(|(a, b)| (a - b).powi(2))
                                .sum::<f64>(),
                        )
                    })
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap()
                    .0;
                labels[best] == y
            })
            .count();
        hits as f64 / ys.len() as f64
    }

    #[test]
    fn finds_the_discriminant_plane_under_nuisance_variance() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
        let (xs, ys) = classes(&mut rng, 12, 200);
        let lda = Lda::fit(&xs, &ys, 2, 0.0).unwrap();
        // The two directions live in the first two axes.
        for k in 0..2 {
            let row = &lda.projection[k * 12..(k + 1) * 12];
            let inside: f64 = row[..2].iter().map(|v| v * v).sum();
            let total: f64 = row.iter().map(|v| v * v).sum();
            assert!(inside / total > 0.98, "direction {k}: {row:?}");
        }
        let (tx, ty) = classes(&mut rng, 12, 100);
        assert!(nearest_centroid_accuracy(&lda, &tx, &ty) > 0.95);
    }

    #[test]
    fn is_deterministic_and_refuses_impossible_sizes() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        let (xs, ys) = classes(&mut rng, 5, 30);
        assert_eq!(
            Lda::fit(&xs, &ys, 3, 0.1).unwrap(),
            Lda::fit(&xs, &ys, 3, 0.1).unwrap()
        );
        let e = Lda::fit(&xs, &ys, 4, 0.1).unwrap_err().to_string();
        assert!(e.contains("classes - 1 = 3"), "{e}");
        assert!(Lda::fit(&xs[..3], &ys, 2, 0.1).is_err());
    }
}
