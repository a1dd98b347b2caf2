//! A sum tree (and min tree) over priorities, for proportional prioritised replay (Schaul et al.
//! 2016, sec. 3.3 and appendix B.2.1).
//!
//! The leaves are padded to a power of two and stored heap-style: node 1 is the root, the
//! children of node `i` are `2i` and `2i + 1`, leaf `j` is node `size + j`. Updating a leaf
//! recomputes its ancestors from their children (never by adding a delta), so the sums do not
//! drift however many updates are made.

use super::ReplayError;
use serde::{Deserialize, Serialize};

/// Priorities of `len` leaves, with their total, their smallest positive value and sampling
/// proportional to them, all in O(log len).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(try_from = "SumTreeLeaves")]
pub struct SumTree {
    len: usize,
    /// Number of leaves after padding: a power of two, at least `len`.
    size: usize,
    /// Sums, heap-ordered; `sum[0]` is unused.
    sum: Vec<f64>,
    /// Smallest positive leaf below each node (`+inf` where all are zero), heap-ordered.
    min: Vec<f64>,
}

/// What a checkpoint stores of a sum tree: its leaves. The inner nodes are rebuilt.
#[derive(Deserialize)]
struct SumTreeLeaves {
    leaves: Vec<f64>,
}

/// [`SumTreeLeaves`] borrowed, so that saving does not copy the tree.
#[derive(Serialize)]
struct SumTreeLeavesRef<'a> {
    leaves: &'a [f64],
}

impl SumTree {
    /// A tree of `capacity` leaves, all zero.
    pub fn new(capacity: usize) -> Result<SumTree, ReplayError> {
        if capacity == 0 {
            return Err(ReplayError::ZeroCapacity);
        }
        let size = capacity.next_power_of_two();
        Ok(SumTree {
            len: capacity,
            size,
            sum: vec![0.0; 2 * size],
            min: vec![f64::INFINITY; 2 * size],
        })
    }

    /// A tree with the given leaves.
    pub fn from_leaves(leaves: &[f64]) -> Result<SumTree, ReplayError> {
        let mut tree = SumTree::new(leaves.len())?;
        for (i, &p) in leaves.iter().enumerate() {
            check_priority(p)?;
            tree.sum[tree.size + i] = p;
            tree.min[tree.size + i] = min_leaf(p);
        }
        for node in (1..tree.size).rev() {
            tree.refresh(node);
        }
        Ok(tree)
    }

    /// The number of leaves.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the tree has no leaves (never: a tree has at least one).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The leaves, in order.
    pub fn leaves(&self) -> &[f64] {
        &self.sum[self.size..self.size + self.len]
    }

    /// Sets leaf `i` to priority `p` (finite, >= 0).
    pub fn update(&mut self, i: usize, p: f64) -> Result<(), ReplayError> {
        if i >= self.len {
            return Err(ReplayError::IndexOutOfRange {
                index: i,
                len: self.len,
            });
        }
        check_priority(p)?;
        let mut node = self.size + i;
        self.sum[node] = p;
        self.min[node] = min_leaf(p);
        while node > 1 {
            node /= 2;
            self.refresh(node);
        }
        Ok(())
    }

    /// The priority of leaf `i`, or `None` outside the tree.
    pub fn get(&self, i: usize) -> Option<f64> {
        (i < self.len).then(|| self.sum[self.size + i])
    }

    /// The sum of all priorities.
    pub fn total(&self) -> f64 {
        self.sum[1]
    }

    /// The smallest positive priority, or `None` when all are zero. Zero leaves are empty
    /// slots, not transitions of zero probability, so they do not count: the largest
    /// importance weight `(N P_min)^-beta` comes from this value.
    pub fn min(&self) -> Option<f64> {
        let m = self.min[1];
        m.is_finite().then_some(m)
    }

    /// The leaf `i` where the running sum of priorities passes `mass`:
    /// `prefix(i) <= mass < prefix(i + 1)`, with `prefix(i)` the sum of leaves before `i`.
    ///
    /// `mass` is clamped to `[0, total)`, and where float error puts it at the right edge the
    /// descent keeps to subtrees of positive mass, so the leaf returned always has a positive
    /// priority (and lies inside the tree). `None` when the total is zero.
    pub fn find_prefix_sum(&self, mass: f64) -> Option<usize> {
        if self.total() <= 0.0 {
            return None;
        }
        let mut mass = if mass.is_nan() { 0.0 } else { mass.max(0.0) };
        let mut node = 1;
        while node < self.size {
            let left = 2 * node;
            let right = left + 1;
            // The right subtree is taken only when it holds mass, the left one only when the
            // right one is empty or the mass falls in the left one; every node visited has
            // positive mass, so the leaf reached does too.
            if (mass < self.sum[left] || self.sum[right] <= 0.0) && self.sum[left] > 0.0 {
                node = left;
            } else {
                mass -= self.sum[left];
                node = right;
            }
        }
        Some(node - self.size)
    }

    fn refresh(&mut self, node: usize) {
        let (l, r) = (2 * node, 2 * node + 1);
        self.sum[node] = self.sum[l] + self.sum[r];
        self.min[node] = self.min[l].min(self.min[r]);
    }
}

fn check_priority(p: f64) -> Result<(), ReplayError> {
    if p.is_finite() && p >= 0.0 {
        Ok(())
    } else {
        Err(ReplayError::InvalidPriority { priority: p })
    }
}

/// A leaf's value in the min tree: zero leaves are empty and never the minimum.
fn min_leaf(p: f64) -> f64 {
    if p > 0.0 {
        p
    } else {
        f64::INFINITY
    }
}

impl Serialize for SumTree {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        SumTreeLeavesRef {
            leaves: self.leaves(),
        }
        .serialize(serializer)
    }
}

impl TryFrom<SumTreeLeaves> for SumTree {
    type Error = ReplayError;

    fn try_from(state: SumTreeLeaves) -> Result<SumTree, ReplayError> {
        SumTree::from_leaves(&state.leaves)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};

    /// The running sums of the leaves, computed naively: `prefix[i]` is the sum before leaf `i`.
    fn prefix_sums(leaves: &[f64]) -> Vec<f64> {
        let mut prefix = vec![0.0];
        for &p in leaves {
            prefix.push(prefix.last().unwrap() + p);
        }
        prefix
    }

    #[test]
    fn hand_made_tree() {
        let mut tree = SumTree::new(3).unwrap();
        tree.update(0, 1.0).unwrap();
        tree.update(1, 0.0).unwrap();
        tree.update(2, 3.0).unwrap();
        assert_eq!(tree.total(), 4.0);
        assert_eq!(tree.min(), Some(1.0));
        assert_eq!(tree.get(2), Some(3.0));
        assert_eq!(tree.get(3), None);
        assert_eq!(tree.find_prefix_sum(0.0), Some(0));
        assert_eq!(tree.find_prefix_sum(0.999), Some(0));
        // Leaf 1 is empty: mass 1.0 falls in leaf 2.
        assert_eq!(tree.find_prefix_sum(1.0), Some(2));
        assert_eq!(tree.find_prefix_sum(3.999), Some(2));
    }

    #[test]
    fn the_right_edge_never_returns_an_empty_or_padding_leaf() {
        let mut tree = SumTree::new(5).unwrap();
        tree.update(1, 0.1).unwrap();
        tree.update(2, 0.2).unwrap();
        for mass in [
            tree.total(),
            tree.total() * (1.0 + 1e-12),
            1e300,
            f64::INFINITY,
        ] {
            assert_eq!(tree.find_prefix_sum(mass), Some(2), "mass {mass}");
        }
        assert_eq!(tree.find_prefix_sum(-1.0), Some(1));
        assert_eq!(tree.find_prefix_sum(f64::NAN), Some(1));
    }

    #[test]
    fn an_empty_tree_has_no_leaf_to_find() {
        let tree = SumTree::new(4).unwrap();
        assert_eq!(tree.find_prefix_sum(0.0), None);
        assert_eq!(tree.min(), None);
        assert_eq!(tree.total(), 0.0);
    }

    #[test]
    fn bad_arguments_are_errors() {
        assert_eq!(SumTree::new(0), Err(ReplayError::ZeroCapacity));
        let mut tree = SumTree::new(2).unwrap();
        assert_eq!(
            tree.update(2, 1.0),
            Err(ReplayError::IndexOutOfRange { index: 2, len: 2 })
        );
        for p in [-1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                tree.update(0, p),
                Err(ReplayError::InvalidPriority { .. })
            ));
        }
        assert!(SumTree::from_leaves(&[1.0, -2.0]).is_err());
    }

    #[test]
    fn serde_keeps_the_leaves_and_rebuilds_the_nodes() {
        let tree = SumTree::from_leaves(&[0.5, 0.0, 2.25, 1.0, 0.125]).unwrap();
        let json = serde_json::to_string(&tree).unwrap();
        let back: SumTree = serde_json::from_str(&json).unwrap();
        assert_eq!(back, tree);
        assert!(serde_json::from_str::<SumTree>(r#"{"leaves":[1.0,-1.0]}"#).is_err());
    }

    proptest! {
        // Failures are reported, not saved beside the sources.
        #![proptest_config(ProptestConfig {
            failure_persistence: None,
            ..ProptestConfig::default()
        })]

        #[test]
        fn total_and_min_follow_random_updates(
            len in 1usize..40,
            updates in proptest::collection::vec((0usize..40, 0u32..50), 0..200),
        ) {
            let mut tree = SumTree::new(len).unwrap();
            let mut leaves = vec![0.0; len];
            for (i, p) in updates {
                let (i, p) = (i % len, f64::from(p) * 0.25);
                tree.update(i, p).unwrap();
                leaves[i] = p;
            }
            prop_assert_eq!(tree.leaves(), &leaves[..]);
            prop_assert_eq!(tree.total(), leaves.iter().sum::<f64>());
            let min = leaves.iter().copied().filter(|&p| p > 0.0).reduce(f64::min);
            prop_assert_eq!(tree.min(), min);
        }

        #[test]
        fn find_prefix_sum_returns_the_leaf_whose_interval_holds_the_mass(
            leaves in proptest::collection::vec(0u32..20, 1..40),
            u in 0.0f64..1.0,
        ) {
            // Multiples of 1/4 keep every sum exact, so the intervals are exact too.
            let leaves: Vec<f64> = leaves.into_iter().map(|p| f64::from(p) * 0.25).collect();
            let tree = SumTree::from_leaves(&leaves).unwrap();
            let prefix = prefix_sums(&leaves);
            let total = *prefix.last().unwrap();
            if total == 0.0 {
                prop_assert_eq!(tree.find_prefix_sum(0.0), None);
            } else {
                // Test both the interval edges and a point inside.
                let mut masses: Vec<f64> =
                    prefix.iter().copied().filter(|&m| m < total).collect();
                masses.push(u * total);
                for mass in masses {
                    let i = tree.find_prefix_sum(mass).unwrap();
                    prop_assert!(leaves[i] > 0.0);
                    prop_assert!(prefix[i] <= mass && mass < prefix[i + 1],
                        "mass {} leaf {} in [{}, {})", mass, i, prefix[i], prefix[i + 1]);
                }
            }
        }
    }

    #[test]
    fn sampling_frequencies_are_proportional_to_priority() {
        let leaves = [1.0, 0.0, 2.0, 3.0, 0.5, 0.0, 3.5];
        let tree = SumTree::from_leaves(&leaves).unwrap();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let draws = 200_000;
        let mut counts = [0usize; 7];
        for _ in 0..draws {
            let mass = rng.random::<f64>() * tree.total();
            counts[tree.find_prefix_sum(mass).unwrap()] += 1;
        }
        for (i, &p) in leaves.iter().enumerate() {
            let expected = p / tree.total();
            let freq = counts[i] as f64 / draws as f64;
            // Binomial standard deviation is below 0.0012 here; 0.01 is a loose bound.
            assert!(
                (freq - expected).abs() < 0.01,
                "leaf {i}: {freq} vs {expected}"
            );
        }
        assert_eq!(counts[1] + counts[5], 0);
    }
}
