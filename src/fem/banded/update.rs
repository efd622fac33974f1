//! Redoing a factor after its matrix changed on the diagonal: from each block's first
//! changed row on, until the rows come out bitwise unchanged.

use super::cholesky::{BandedCholesky, NotPositiveDefinite};
use super::factor::factor_row;
use super::storage::SymBanded;

impl BandedCholesky {
    /// Refactor after a change of A's diagonal entries at `rows` (ascending; `a` is the new
    /// matrix, `self` the factor of one that differs from it only there), bitwise what
    /// [`Self::factor`] of `a` gives, doing only the rows that can change. Row i of L depends
    /// only on row i of A and on rows i−b..i of L, so in each diagonal block (which a change on
    /// the diagonal leaves as it is) the rows before the block's first changed row stay; from
    /// there the rows are computed again until b consecutive rows come out bitwise unchanged
    /// with no changed row of A ahead, after which nothing can change any more (the
    /// computation has the same inputs); a later changed row of A resumes it there.
    ///
    /// On an error (the same as [`Self::factor`] of `a` reports) the factor is left partly
    /// updated: [`Self::revert_diagonal`] with the old matrix restores it.
    pub fn update_diagonal(
        &mut self,
        a: &SymBanded,
        rows: &[usize],
    ) -> Result<(), NotPositiveDefinite> {
        self.refactor(a, rows, true)
    }

    /// Undo a failed [`Self::update_diagonal`]: `a` is the matrix factored before it, `rows`
    /// the same. Every row of each block from its first listed row on is computed again
    /// (no early stop), which gives the old factor bitwise (that matrix factored before).
    pub fn revert_diagonal(&mut self, a: &SymBanded, rows: &[usize]) {
        self.refactor(a, rows, false)
            .expect("the matrix factored before the failed update");
    }

    pub(super) fn refactor(
        &mut self,
        a: &SymBanded,
        rows: &[usize],
        stop_early: bool,
    ) -> Result<(), NotPositiveDefinite> {
        assert_eq!((a.n, a.bw), (self.n, self.bw));
        debug_assert!(rows.windows(2).all(|r| r[0] < r[1]) && rows.iter().all(|&r| r < a.n));
        let stride = a.bw + 1;
        if self.parts.is_empty() {
            return self.refactor_rows(&a.a, stride, 0, rows, stop_early);
        }
        let mut rest = rows;
        for (bl, f) in &mut self.parts {
            let k = rest.partition_point(|&r| r < bl.start + bl.n);
            let (mine, more) = rest.split_at(k);
            rest = more;
            if !mine.is_empty() {
                f.refactor_rows(&a.a, stride, bl.start, mine, stop_early)
                    .map_err(|e| NotPositiveDefinite {
                        row: e.row + bl.start,
                        pivot: e.pivot,
                    })?;
            }
        }
        Ok(())
    }

    /// [`Self::refactor`] of an unsplit factor: its row i is row `offset + i` of `a` (rows of
    /// `stride` entries; a block's first entries, as [`SymBanded::sub`] takes them), `rows`
    /// the changed rows of `a`, all in this block.
    pub(super) fn refactor_rows(
        &mut self,
        a: &[f64],
        stride: usize,
        offset: usize,
        rows: &[usize],
        stop_early: bool,
    ) -> Result<(), NotPositiveDefinite> {
        let (n, b) = (self.n, self.bw);
        let Some(&first) = rows.first() else {
            return Ok(());
        };
        let first = first - offset;
        let (mut next, mut last) = (0, first);
        // Rows just computed (or passed over) in a row whose L came out bitwise unchanged.
        let mut same = 0;
        let mut i = first;
        while i < n {
            while next < rows.len() && rows[next] - offset <= i {
                next += 1;
            }
            let row = &a[(offset + i) * stride..(offset + i) * stride + b + 1];
            if factor_row(&mut self.l, row, i, b)? {
                (same, last) = (0, i);
            } else {
                same += 1;
            }
            i += 1;
            if stop_early && same >= b {
                // L's rows i−b..i are unchanged and so is A up to the next changed row.
                match rows.get(next) {
                    Some(&r) => i = r - offset,
                    None => break,
                }
            }
        }
        self.fill_scaled(first, last + 1);
        self.build_halves();
        Ok(())
    }
}
