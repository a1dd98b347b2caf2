//! A checked, safe face on the `gemm` crate (the kernel burn's `flex` backend multiplies with)
//! for the row-major views the fused cells use.

/// A read-only matrix view: `rows x cols` over `data`, element `(r, c)` at
/// `r * row_stride + c * col_stride`.
#[derive(Clone, Copy)]
pub(crate) struct View<'a> {
    pub data: &'a [f32],
    pub rows: usize,
    pub cols: usize,
    pub row_stride: usize,
    pub col_stride: usize,
}

impl<'a> View<'a> {
    /// A contiguous row-major `rows x cols` matrix starting at `data[0]`.
    pub fn rows(data: &'a [f32], rows: usize, cols: usize) -> View<'a> {
        View {
            data,
            rows,
            cols,
            row_stride: cols,
            col_stride: 1,
        }
    }

    /// The transpose of this view (no copy).
    pub fn t(self) -> View<'a> {
        View {
            data: self.data,
            rows: self.cols,
            cols: self.rows,
            row_stride: self.col_stride,
            col_stride: self.row_stride,
        }
    }

    /// One past the largest offset the view reads (0 for an empty view).
    fn extent(&self) -> usize {
        if self.rows == 0 || self.cols == 0 {
            0
        } else {
            (self.rows - 1) * self.row_stride + (self.cols - 1) * self.col_stride + 1
        }
    }
}

/// `dst = a * b` (or `dst += a * b` when `accumulate`), `dst` row-major `a.rows x b.cols` with
/// row stride `dst_row_stride`.
///
/// # Panics
/// When the shapes disagree or a view reaches past its slice: both are bugs of the caller
/// (the fused cells size every buffer from one set of dimensions).
pub(crate) fn matmul(dst: &mut [f32], dst_row_stride: usize, a: View, b: View, accumulate: bool) {
    let (m, k, n) = (a.rows, a.cols, b.cols);
    assert_eq!(b.rows, k, "matmul: inner dimensions differ");
    assert!(a.extent() <= a.data.len(), "matmul: lhs view out of bounds");
    assert!(b.extent() <= b.data.len(), "matmul: rhs view out of bounds");
    if m == 0 || n == 0 {
        return;
    }
    assert!(
        (m - 1) * dst_row_stride + n <= dst.len() && n <= dst_row_stride,
        "matmul: destination out of bounds"
    );
    if k == 0 {
        if !accumulate {
            for r in 0..m {
                dst[r * dst_row_stride..][..n].fill(0.0);
            }
        }
        return;
    }
    // SAFETY: every offset `gemm` reads or writes lies inside the slices, checked above from
    // the same dimensions and strides passed to it; `dst` is borrowed mutably, so it aliases
    // neither input.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            dst_row_stride as isize,
            accumulate,
            a.data.as_ptr(),
            a.col_stride as isize,
            a.row_stride as isize,
            b.data.as_ptr(),
            b.col_stride as isize,
            b.row_stride as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            // One thread, as burn-flex is built here: the learner's parallelism is the
            // actor thread, and results never depend on a thread pool.
            gemm::Parallelism::None,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(a: View, b: View) -> Vec<f32> {
        let mut out = vec![0.0; a.rows * b.cols];
        for r in 0..a.rows {
            for c in 0..b.cols {
                for k in 0..a.cols {
                    out[r * b.cols + c] += a.data[r * a.row_stride + k * a.col_stride]
                        * b.data[k * b.row_stride + c * b.col_stride];
                }
            }
        }
        out
    }

    #[test]
    fn products_and_transposes_match_the_definition() {
        let a: Vec<f32> = (0..12).map(|i| i as f32 * 0.5 - 2.0).collect();
        let b: Vec<f32> = (0..20).map(|i| (i as f32).sin()).collect();
        let av = View::rows(&a, 3, 4);
        let bv = View::rows(&b, 4, 5);
        let mut out = vec![7.0; 15];
        matmul(&mut out, 5, av, bv, false);
        for (x, y) in out.iter().zip(naive(av, bv)) {
            assert!((x - y).abs() < 1e-5);
        }
        // aᵀ (4x3) times a (3x4), accumulated onto ones.
        let mut acc = vec![1.0; 16];
        matmul(&mut acc, 4, av.t(), av, true);
        for (x, y) in acc.iter().zip(naive(av.t(), av)) {
            assert!((x - (y + 1.0)).abs() < 1e-4);
        }
    }

    #[test]
    fn a_strided_destination_leaves_other_columns_alone() {
        let a = [1.0, 2.0];
        let b = [3.0, 4.0];
        let mut dst = [9.0; 4]; // a 2x2 product written into columns 0..2 of rows of stride 2
        matmul(
            &mut dst,
            2,
            View::rows(&a, 2, 1),
            View::rows(&b, 1, 2),
            false,
        );
        assert_eq!(dst, [3.0, 4.0, 6.0, 8.0]);
    }
}
