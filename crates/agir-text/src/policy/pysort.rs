//! CPython's `list.sort` (3.11) for fewer than 64 items, with a comparison that need not be an
//! order: TextWorld sorts the leaves of its dependency tree with a `__lt__` that is not
//! transitive, so only the same comparisons, made in the same order, give the same result.
//!
//! Below 64 items CPython's timsort is one run: it counts the longest ascending (or strictly
//! descending, then reversed) prefix, and inserts the rest one by one by binary search
//! (`binarysort`). Longer inputs are sorted the same way here, where CPython would merge runs;
//! the trees TextWorld's quests make never have that many leaves.

/// Sorts `v` as CPython's `sorted(v)` does when `lt(a, b)` is `a < b`.
pub(crate) fn sort<T: Clone>(v: &mut [T], mut lt: impl FnMut(&T, &T) -> bool) {
    let n = v.len();
    if n < 2 {
        return;
    }
    let mut run = 2;
    if lt(&v[1], &v[0]) {
        while run < n && lt(&v[run], &v[run - 1]) {
            run += 1;
        }
        v[..run].reverse();
    } else {
        while run < n && !lt(&v[run], &v[run - 1]) {
            run += 1;
        }
    }
    for start in run..n {
        let pivot = v[start].clone();
        let (mut l, mut r) = (0, start);
        while l < r {
            let p = l + ((r - l) >> 1);
            if lt(&pivot, &v[p]) {
                r = p;
            } else {
                l = p + 1;
            }
        }
        v[l..=start].rotate_right(1);
    }
}

#[cfg(test)]
mod tests {
    use super::sort;

    #[test]
    fn sorts_numbers_like_any_stable_sort() {
        let mut v = vec![5, 1, 4, 1, 5, 9, 2, 6, 5, 3];
        sort(&mut v, |a, b| a < b);
        assert_eq!(v, vec![1, 1, 2, 3, 4, 5, 5, 5, 6, 9]);
        let mut d = vec![9, 7, 5, 3, 1, 2];
        sort(&mut d, |a, b| a < b);
        assert_eq!(d, vec![1, 2, 3, 5, 7, 9]);
    }

    #[test]
    fn is_stable_for_equal_keys() {
        let mut v = vec![(1, 'a'), (0, 'b'), (1, 'c'), (0, 'd')];
        sort(&mut v, |a, b| a.0 < b.0);
        assert_eq!(v, vec![(0, 'b'), (0, 'd'), (1, 'a'), (1, 'c')]);
    }

    /// Outputs of Python 3.11's `sorted` for a random relation that is neither transitive nor
    /// antisymmetric (`class X: __lt__ = lambda s, o: (s.v, o.v) in REL`, `random.seed(7)`).
    #[test]
    fn gives_pythons_order_for_a_relation_that_is_not_an_order() {
        const REL: &[(u8, u8)] = &[
            (0, 1),
            (0, 2),
            (0, 4),
            (0, 6),
            (1, 0),
            (1, 3),
            (1, 5),
            (1, 6),
            (2, 3),
            (2, 4),
            (3, 1),
            (3, 4),
            (3, 6),
            (4, 0),
            (4, 1),
            (4, 2),
            (4, 5),
            (5, 1),
            (5, 3),
            (5, 4),
            (5, 6),
            (6, 2),
            (6, 5),
        ];
        let cases: &[(&[u8], &[u8])] = &[
            (&[3, 4, 2, 0, 5, 1], &[2, 1, 3, 0, 5, 4]),
            (&[1, 0], &[0, 1]),
            (&[5, 6, 0, 2, 1], &[1, 0, 6, 5, 2]),
            (&[4, 3, 1, 2, 6, 5], &[1, 2, 5, 3, 4, 6]),
            (&[2, 1, 5, 0, 6], &[2, 5, 0, 1, 6]),
            (&[3, 1, 2, 4, 0, 6, 5], &[0, 4, 1, 2, 5, 3, 6]),
            (&[0, 1, 6, 2, 3, 5, 4], &[1, 0, 5, 3, 6, 4, 2]),
            (&[1, 4, 5, 6, 3], &[3, 6, 5, 4, 1]),
            (&[3, 6, 4, 5, 2], &[5, 3, 6, 2, 4]),
            (&[4, 2, 5, 1, 0, 6], &[2, 1, 6, 5, 0, 4]),
            (&[0, 5, 4, 6], &[4, 0, 6, 5]),
            (&[6, 2, 0], &[0, 6, 2]),
        ];
        for (input, python) in cases {
            let mut v = input.to_vec();
            sort(&mut v, |a, b| REL.contains(&(*a, *b)));
            assert_eq!(&v, python, "sorted({input:?})");
        }
    }
}
