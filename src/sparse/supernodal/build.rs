//! The steps of [`super::Tree::new`]: from faer's supernodal structure
//! (first columns `begin`, row patterns `P_s` below the diagonal blocks) to
//! the tree the numeric phases walk — the owner of each column, the parent
//! of each supernode, the update lists, the extend-add positions, children,
//! work estimates, the postorder — and the map of the entries of `A` into
//! the factor's storage.

use rayon::prelude::*;

/// The entries of the lower pattern of `A` (original order, `row ≥ col`) in
/// *tree order*: bucketed by their column in the permuted lower triangle.
pub(crate) struct Entries {
    /// Entries of permuted column `c`: `bucket[c]..bucket[c + 1]`.
    bucket: Vec<usize>,
    /// Index of each entry in the original pattern, and its permuted row.
    a_src: Vec<usize>,
    a_row: Vec<usize>,
    /// `perm[new] = old`.
    pub(super) perm: Vec<usize>,
}

impl Entries {
    /// The entries of the lower pattern `(col_ptr, row_idx)` of `A`, permuted
    /// by `perm_inv` (`perm_inv[old] = new`).
    pub(crate) fn new(perm_inv: &[usize], col_ptr: &[usize], row_idx: &[usize]) -> Self {
        let n = perm_inv.len();
        let nnz = row_idx.len();
        let mut bucket = vec![0usize; n + 1];
        for j in 0..col_ptr.len() - 1 {
            for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
                bucket[perm_inv[i].min(perm_inv[j]) + 1] += 1;
            }
        }
        for c in 0..n {
            bucket[c + 1] += bucket[c];
        }
        let mut next = bucket.clone();
        let mut a_src = vec![0usize; nnz];
        let mut a_row = vec![0usize; nnz];
        for j in 0..col_ptr.len() - 1 {
            for p in col_ptr[j]..col_ptr[j + 1] {
                let (pi, pj) = (perm_inv[row_idx[p]], perm_inv[j]);
                let c = pi.min(pj);
                a_src[next[c]] = p;
                a_row[next[c]] = pi.max(pj);
                next[c] += 1;
            }
        }
        let mut perm = vec![0usize; n];
        for (old, &new) in perm_inv.iter().enumerate() {
            perm[new] = old;
        }
        Self {
            bucket,
            a_src,
            a_row,
            perm,
        }
    }

    /// `values` (indexed like the original pattern) in tree order, the order
    /// [`super::Tree::factor`] reads.
    pub(crate) fn gather(&self, values: &[f64]) -> Vec<f64> {
        self.a_src.iter().map(|&p| values[p]).collect()
    }
}

/// The supernodal structure the steps read: supernode `s` has the columns
/// `begin[s]..begin[s + 1]` and the rows `rows[row_ptr[s]..row_ptr[s + 1]]`
/// (ascending) below its diagonal block.
pub(super) struct Shape<'a> {
    pub begin: &'a [usize],
    pub row_ptr: &'a [usize],
    pub rows: &'a [usize],
}

/// Children of each supernode (`kids[kid_ptr[s]..kid_ptr[s + 1]]`,
/// ascending) and the roots of the forest.
pub(super) struct Children {
    pub kid_ptr: Vec<usize>,
    pub kids: Vec<usize>,
    pub roots: Vec<usize>,
}

/// Estimated work: `c r²` flops of supernode `s` alone (`c` columns, `r`
/// rows), the flops and the stored entries `c r` of its subtree.
pub(super) struct Work {
    pub own_flops: Vec<f64>,
    pub subtree_flops: Vec<f64>,
    pub subtree_nnz: Vec<f64>,
}

/// Supernodes in postorder; the subtree of `s` is `post[first[s]..=at_post[s]]`.
pub(super) struct Postorder {
    pub post: Vec<usize>,
    pub first: Vec<usize>,
    pub at_post: Vec<usize>,
}

impl Shape<'_> {
    fn count(&self) -> usize {
        self.begin.len() - 1
    }

    fn pattern(&self, s: usize) -> &[usize] {
        &self.rows[self.row_ptr[s]..self.row_ptr[s + 1]]
    }

    /// The supernode of each column.
    pub fn owners(&self) -> Vec<usize> {
        let mut owner = vec![0usize; self.begin[self.count()]];
        for s in 0..self.count() {
            owner[self.begin[s]..self.begin[s + 1]].fill(s);
        }
        owner
    }

    /// The parent of each supernode: the owner of its first row below the
    /// diagonal block (`usize::MAX` for a root).
    pub fn parents(&self, owner: &[usize]) -> Vec<usize> {
        (0..self.count())
            .map(|d| self.pattern(d).first().map_or(usize::MAX, |&r| owner[r]))
            .collect()
    }

    /// The supernodes `s` each descendant `d` updates (those owning a row of
    /// `P_d`), inverted into update lists: `updates[upd_ptr[s]..upd_ptr[s +
    /// 1]]`, `d` ascending.
    pub fn update_lists(&self, owner: &[usize]) -> (Vec<usize>, Vec<usize>) {
        let ns = self.count();
        // Each distinct owner of P_d's (ascending) rows, once.
        let targets = |d: usize| {
            let mut last = usize::MAX;
            self.pattern(d).iter().filter_map(move |&r| {
                let s = owner[r];
                (s != last).then(|| {
                    last = s;
                    s
                })
            })
        };
        let mut upd_ptr = vec![0usize; ns + 1];
        for d in 0..ns {
            for s in targets(d) {
                upd_ptr[s + 1] += 1;
            }
        }
        for s in 0..ns {
            upd_ptr[s + 1] += upd_ptr[s];
        }
        let mut fill = upd_ptr.clone();
        let mut updates = vec![0usize; upd_ptr[ns]];
        for d in 0..ns {
            for s in targets(d) {
                updates[fill[s]] = d;
                fill[s] += 1;
            }
        }
        (upd_ptr, updates)
    }

    /// Position of each row of `P_c` in the rows `J_s ∪ P_s` of the parent
    /// `s` (below `|J_s|`: row of `J_s`; else `|J_s|` + index in `P_s`), laid
    /// out like `rows`. `P_c ⊆ J_s ∪ P_s` (elimination-tree property, kept by
    /// the amalgamation of supernodes): the positions by merging the two
    /// sorted patterns; an error if the structure is not such a tree.
    pub fn extend_add_positions(&self, parent: &[usize]) -> Result<Vec<u32>, String> {
        let mut rel = vec![0u32; self.rows.len()];
        for (c, &s) in parent.iter().enumerate() {
            if s == usize::MAX {
                continue;
            }
            let (b, e) = (self.begin[s], self.begin[s + 1]);
            let ps = self.pattern(s);
            let mut at = 0usize;
            for (q, &r) in self.pattern(c).iter().enumerate() {
                let pos = if (b..e).contains(&r) {
                    r - b
                } else {
                    while at < ps.len() && ps[at] < r {
                        at += 1;
                    }
                    if at == ps.len() || ps[at] != r {
                        return Err(format!(
                            "row {r} of supernode {c} is not in its parent {s}: the \
                             symbolic structure is not an elimination tree"
                        ));
                    }
                    (e - b) + at
                };
                rel[self.row_ptr[c] + q] =
                    u32::try_from(pos).map_err(|_| "a supernode is too large".to_string())?;
            }
        }
        Ok(rel)
    }

    /// Work estimates (children have smaller indices than parents).
    pub fn work(&self, parent: &[usize]) -> Work {
        let ns = self.count();
        let mut w = Work {
            own_flops: vec![0.0; ns],
            subtree_flops: vec![0.0; ns],
            subtree_nnz: vec![0.0; ns],
        };
        for s in 0..ns {
            let c = (self.begin[s + 1] - self.begin[s]) as f64;
            let r = c + self.pattern(s).len() as f64;
            w.own_flops[s] = c * r * r;
            w.subtree_flops[s] += w.own_flops[s];
            w.subtree_nnz[s] += c * r;
            if parent[s] != usize::MAX {
                w.subtree_flops[parent[s]] += w.subtree_flops[s];
                w.subtree_nnz[parent[s]] += w.subtree_nnz[s];
            }
        }
        w
    }

    /// The offset of each entry of `A` in its supernode's value block
    /// (column-major, `(|J_s| + |P_s|) × |J_s|`), one supernode per task (a
    /// supernode's columns are consecutive, so its entries are too): `a_ptr`
    /// (entries of `s`: `a_ptr[s]..a_ptr[s + 1]`) and `a_dst`. An error if an
    /// entry has no place in the factor.
    pub fn scatter_map(&self, entries: &Entries) -> Result<(Vec<usize>, Vec<u32>), String> {
        let (ns, n) = (self.count(), self.begin[self.count()]);
        let Entries {
            bucket,
            a_src,
            a_row,
            ..
        } = entries;
        let a_ptr: Vec<usize> = self.begin.iter().map(|&c| bucket[c]).collect();
        let mut a_dst = vec![0u32; a_src.len()];
        let mut parts: Vec<(usize, &mut [u32])> = Vec::with_capacity(ns);
        let mut rest = a_dst.as_mut_slice();
        for s in 0..ns {
            let (head, tail) = rest.split_at_mut(a_ptr[s + 1] - a_ptr[s]);
            parts.push((s, head));
            rest = tail;
        }
        parts.into_par_iter().try_for_each_init(
            || vec![u32::MAX; n],
            |local, (s, dst)| -> Result<(), String> {
                let (b, e) = (self.begin[s], self.begin[s + 1]);
                let ncols = e - b;
                let nrows = ncols + self.pattern(s).len();
                for (k, &r) in self.pattern(s).iter().enumerate() {
                    local[r] = (ncols + k) as u32;
                }
                for c in b..e {
                    for q in bucket[c]..bucket[c + 1] {
                        let r = a_row[q];
                        let row = if r < e {
                            r - b
                        } else if local[r] != u32::MAX {
                            local[r] as usize
                        } else {
                            return Err(format!(
                                "entry {} of the matrix (permuted column {c}) has no place \
                                 in the symbolic factor",
                                a_src[q]
                            ));
                        };
                        dst[q - a_ptr[s]] = u32::try_from((c - b) * nrows + row)
                            .map_err(|_| "a supernode is too large".to_string())?;
                    }
                }
                for &r in self.pattern(s) {
                    local[r] = u32::MAX;
                }
                Ok(())
            },
        )?;
        Ok((a_ptr, a_dst))
    }
}

impl Children {
    /// The children lists and roots of the forest given by `parent`.
    pub fn of(parent: &[usize]) -> Children {
        let ns = parent.len();
        let mut kid_ptr = vec![0usize; ns + 1];
        for &p in parent {
            if p != usize::MAX {
                kid_ptr[p + 1] += 1;
            }
        }
        for s in 0..ns {
            kid_ptr[s + 1] += kid_ptr[s];
        }
        let mut at = kid_ptr.clone();
        let mut kids = vec![0usize; kid_ptr[ns]];
        let mut roots = Vec::new();
        for (d, &p) in parent.iter().enumerate() {
            if p == usize::MAX {
                roots.push(d);
            } else {
                kids[at[p]] = d;
                at[p] += 1;
            }
        }
        Children {
            kid_ptr,
            kids,
            roots,
        }
    }
}

impl Postorder {
    /// Depth-first postorder of the forest, children in ascending order.
    pub fn of(kid_ptr: &[usize], kids: &[usize], roots: &[usize]) -> Postorder {
        let ns = kid_ptr.len() - 1;
        let mut o = Postorder {
            post: Vec::with_capacity(ns),
            first: vec![0usize; ns],
            at_post: vec![0usize; ns],
        };
        let mut stack: Vec<(usize, usize)> = Vec::new();
        for &r in roots {
            stack.push((r, 0));
            o.first[r] = o.post.len();
            while let Some(&mut (s, ref mut next)) = stack.last_mut() {
                let ks = &kids[kid_ptr[s]..kid_ptr[s + 1]];
                if *next < ks.len() {
                    let c = ks[*next];
                    *next += 1;
                    o.first[c] = o.post.len();
                    stack.push((c, 0));
                } else {
                    o.at_post[s] = o.post.len();
                    o.post.push(s);
                    stack.pop();
                }
            }
        }
        o
    }
}
