//! Clipping a convex polygon by a half-plane, keeping edge labels.

use crate::{EdgeLabel, Vec2};

/// The half-plane `{q : n·q ≤ c}` with unit normal `n`; vertices with
/// `n·q - c ≤ eps` count as inside. Its boundary becomes an edge labelled
/// `label`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct HalfPlane {
    pub n: Vec2,
    pub c: f64,
    pub eps: f64,
    pub label: EdgeLabel,
}

/// Clips the convex CCW polygon (`verts`, `labels`) by `hp`, writing the
/// result into (`out_v`, `out_l`).
pub(crate) fn clip_half_plane(
    verts: &[Vec2],
    labels: &[EdgeLabel],
    hp: HalfPlane,
    out_v: &mut Vec<Vec2>,
    out_l: &mut Vec<EdgeLabel>,
) {
    let HalfPlane {
        n,
        c,
        eps,
        label: line_label,
    } = hp;
    out_v.clear();
    out_l.clear();
    let m = verts.len();
    if m == 0 {
        return;
    }
    for k in 0..m {
        let cur = verts[k];
        let next = verts[(k + 1) % m];
        let s_cur = n.dot(&cur) - c;
        let s_next = n.dot(&next) - c;
        let cur_in = s_cur <= eps;
        let next_in = s_next <= eps;
        if cur_in {
            out_v.push(cur);
            if next_in {
                out_l.push(labels[k]);
            } else {
                // Leaves through the line: the piece of edge k up to the
                // crossing, then the clipping line itself.
                out_l.push(labels[k]);
                out_v.push(crossing(cur, next, s_cur, s_next));
                out_l.push(line_label);
            }
        } else if next_in {
            // Enters: the crossing starts the rest of edge k.
            out_v.push(crossing(cur, next, s_cur, s_next));
            out_l.push(labels[k]);
        }
    }
}

fn crossing(a: Vec2, b: Vec2, sa: f64, sb: f64) -> Vec2 {
    let t = sa / (sa - sb);
    let t = t.clamp(0.0, 1.0);
    a + (b - a) * t
}

/// Merges consecutive vertices closer than `merge` (cyclically). When
/// `v[k] ≈ v[k+1]`, the vertex `v[k+1]` goes and `v[k]` takes over the label of
/// the edge that started at `v[k+1]`.
pub(crate) fn merge_close(verts: &mut Vec<Vec2>, labels: &mut Vec<EdgeLabel>, merge: f64) {
    let mut k = 0;
    while verts.len() >= 2 && k < verts.len() {
        let next = (k + 1) % verts.len();
        if (verts[next] - verts[k]).norm() <= merge {
            labels[k] = labels[next];
            verts.remove(next);
            labels.remove(next);
            if next < k {
                k -= 1;
            }
        } else {
            k += 1;
        }
    }
}
