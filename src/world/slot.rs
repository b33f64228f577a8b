//! Slot geometry: a free region that is the union of tubes around centre-line segments, in up
//! to three chosen pose coordinates, with a uniform-grid spatial index so that a contact query
//! looks at a handful of tubes however large the maze.
//!
//! Distances are measured in *slot space*: translations in m, rotations as arc length on a
//! lever (`lever_m · angle`), so one wall stiffness in N/m serves every coordinate.

use crate::spec::Coord;
use crate::world::schema::{CornerStyle, SlotDef};

/// Most slot coordinates a slot can have.
pub const MAX_SLOT_DIMS: usize = 3;

/// A point or vector in slot space (unused trailing components are zero).
pub type SlotVec = [f64; MAX_SLOT_DIMS];

fn sub(a: &SlotVec, b: &SlotVec) -> SlotVec {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: &SlotVec, b: &SlotVec) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: &SlotVec) -> f64 {
    dot(a, a).sqrt()
}

/// One tube: a segment from `a` along unit `dir` of length `len`, in slot space.
#[derive(Clone, Debug)]
struct Tube {
    a: SlotVec,
    dir: SlotVec,
    len: f64,
}

/// The result of a contact query: how far outside the free region a point is and in which
/// direction (the outward unit normal of the nearest tube surface).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlotContact {
    /// Distance outside the free region in m (0 when inside).
    pub penetration_m: f64,
    /// Outward unit normal in slot space (zero when inside).
    pub normal: SlotVec,
}

impl SlotContact {
    const FREE: SlotContact = SlotContact {
        penetration_m: 0.0,
        normal: [0.0; MAX_SLOT_DIMS],
    };
}

/// What [`SlotGeometry::contact_cached`] remembers between queries: the nearest tube of the
/// last scan, the index cell it scanned, where, and by how much the runner-up was farther.
/// It changes how much work a query does, never its result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactCache {
    tube: u32,
    cell: u32,
    at: SlotVec,
    gap_m: f64,
}

impl ContactCache {
    /// Rounding slack on the margin in m (far above the error of a distance, far below any
    /// clearance).
    const SLACK_M: f64 = 1e-9;
}

impl Default for ContactCache {
    /// No scan yet: the first query scans.
    fn default() -> Self {
        ContactCache {
            tube: 0,
            cell: GridIndex::NO_CELL,
            at: [0.0; MAX_SLOT_DIMS],
            gap_m: 0.0,
        }
    }
}

/// The compiled slot: tubes in slot space and a spatial index over them.
#[derive(Clone, Debug)]
pub struct SlotGeometry {
    dims: usize,
    coords: Vec<Coord>,
    /// Per slot coordinate: 1 for translations, the lever in m for rotations.
    scale: SlotVec,
    clearance_m: f64,
    corners: CornerStyle,
    tubes: Vec<Tube>,
    index: GridIndex,
}

impl SlotGeometry {
    /// Compile a slot definition. `margin_m` is how far outside the free region a query may
    /// be and still find its nearest tube through the index (the divergence bound).
    pub fn new(def: &SlotDef, margin_m: f64) -> SlotGeometry {
        let dims = def.coords.len().min(MAX_SLOT_DIMS);
        let mut scale = [1.0; MAX_SLOT_DIMS];
        for (i, c) in def.coords.iter().take(dims).enumerate() {
            if c.is_rotation() {
                scale[i] = def.lever_m;
            }
        }
        let to_slot = |p: &[f64]| {
            let mut s = [0.0; MAX_SLOT_DIMS];
            for i in 0..dims {
                s[i] = p.get(i).copied().unwrap_or(0.0) * scale[i];
            }
            s
        };
        let mut tubes = Vec::with_capacity(def.tubes.len());
        for &(i, j) in &def.tubes {
            let (Some(pa), Some(pb)) = (def.points.get(i), def.points.get(j)) else {
                continue; // validation reports bad indices; the simulator skips them
            };
            let a = to_slot(pa);
            let b = to_slot(pb);
            let d = sub(&b, &a);
            let len = norm(&d);
            if len <= 0.0 {
                continue;
            }
            tubes.push(Tube {
                a,
                dir: [d[0] / len, d[1] / len, d[2] / len],
                len,
            });
        }
        let reach = def.clearance_m + margin_m.max(0.0);
        let index = GridIndex::new(&tubes, dims, reach);
        SlotGeometry {
            dims,
            coords: def.coords.iter().take(dims).copied().collect(),
            scale,
            clearance_m: def.clearance_m,
            corners: def.corners,
            tubes,
            index,
        }
    }

    /// Number of slot coordinates.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// The pose coordinates spanning the slot.
    pub fn coords(&self) -> &[Coord] {
        &self.coords
    }

    /// Per-coordinate scale from coordinate units to slot metres.
    pub fn scale(&self) -> &SlotVec {
        &self.scale
    }

    /// Number of tubes.
    pub fn tube_count(&self) -> usize {
        self.tubes.len()
    }

    /// Distance of `s` outside tube `t` (≤ 0 inside) and the outward direction.
    fn tube_distance(&self, t: &Tube, s: &SlotVec) -> (f64, SlotVec) {
        let c = self.clearance_m;
        let rel = sub(s, &t.a);
        let u = dot(&rel, &t.dir);
        let perp = [
            rel[0] - u * t.dir[0],
            rel[1] - u * t.dir[1],
            rel[2] - u * t.dir[2],
        ];
        let rho = norm(&perp);
        match self.corners {
            CornerStyle::Round => {
                let uc = u.clamp(0.0, t.len);
                let d = [
                    rel[0] - uc * t.dir[0],
                    rel[1] - uc * t.dir[1],
                    rel[2] - uc * t.dir[2],
                ];
                let r = norm(&d);
                if r > 1e-15 {
                    (r - c, [d[0] / r, d[1] / r, d[2] / r])
                } else {
                    (-c, [0.0; MAX_SLOT_DIMS])
                }
            }
            CornerStyle::Square => {
                // Distance to a cylinder (a rectangle in 2-D) that reaches `c` beyond each end.
                let du = if u < -c {
                    u + c
                } else if u > t.len + c {
                    u - t.len - c
                } else {
                    0.0
                };
                let dr = (rho - c).max(0.0);
                if du == 0.0 && dr == 0.0 {
                    // Inside: the signed distance is the larger of the two (negative) margins.
                    let inside_u = (-c - u).max(u - t.len - c);
                    return ((rho - c).max(inside_u), [0.0; MAX_SLOT_DIMS]);
                }
                let mut n = [0.0; MAX_SLOT_DIMS];
                for k in 0..MAX_SLOT_DIMS {
                    n[k] = du * t.dir[k];
                    if rho > 1e-15 {
                        n[k] += dr * perp[k] / rho;
                    }
                }
                let d = (du * du + dr * dr).sqrt();
                (d, [n[0] / d, n[1] / d, n[2] / d])
            }
        }
    }

    /// Contact query: zero penetration inside the free region, else the distance to the
    /// nearest tube and the outward normal. Allocates nothing.
    pub fn contact(&self, s: &SlotVec) -> SlotContact {
        self.contact_near(s, &mut 0)
    }

    /// [`contact`](Self::contact) with a hint: `*last` is the tube the previous query found
    /// nearest. A point inside that tube is free without looking at any other, which is the
    /// common case along a path; the hint is updated to the nearest tube found.
    pub fn contact_near(&self, s: &SlotVec, last: &mut u32) -> SlotContact {
        let mut cache = ContactCache {
            tube: *last,
            ..ContactCache::default()
        };
        let c = self.contact_cached(s, &mut cache);
        *last = cache.tube;
        c
    }

    /// [`contact`](Self::contact) for a point that moves a little between queries, with the
    /// same result bit for bit. A scan of the candidate tubes remembers the nearest, the
    /// margin by which the runner-up is farther, and where it was made. Signed distances to
    /// tubes are 1-Lipschitz, so while a point stays in the same index cell (the same
    /// candidates) and has moved less than half that margin from where the scan was made, the
    /// nearest tube is still the same one, unique, and only its distance is computed. A peg
    /// pressed against a wall, which every substep of wall-following is, costs one tube
    /// instead of all candidates.
    pub fn contact_cached(&self, s: &SlotVec, cache: &mut ContactCache) -> SlotContact {
        let nearest = self
            .tubes
            .get(cache.tube as usize)
            .map(|t| self.tube_distance(t, s));
        if let Some((d, _)) = nearest {
            if d <= 0.0 {
                return SlotContact::FREE;
            }
        }
        let cell = self.index.cell(s);
        if let Some((d, n)) = nearest {
            let moved = (s[0] - cache.at[0]).abs()
                + (s[1] - cache.at[1]).abs()
                + (s[2] - cache.at[2]).abs();
            // `moved` (an L1 length) bounds the Euclidean one; the slack covers rounding.
            if cell == cache.cell && 2.0 * moved + ContactCache::SLACK_M < cache.gap_m {
                return if d.is_finite() {
                    SlotContact {
                        penetration_m: d,
                        normal: n,
                    }
                } else {
                    SlotContact::FREE
                };
            }
        }
        let mut best = f64::INFINITY;
        let mut second = f64::INFINITY;
        let mut best_n = [0.0; MAX_SLOT_DIMS];
        let mut best_i = cache.tube;
        let mut visit = |ti: u32| {
            let (d, n) = self.tube_distance(&self.tubes[ti as usize], s);
            if d < best {
                second = best;
                best = d;
                best_n = n;
                best_i = ti;
            } else if d < second {
                second = d;
            }
        };
        match self.index.candidates_in(cell) {
            Some(list) => list.iter().copied().for_each(&mut visit),
            None => (0..self.tubes.len() as u32).for_each(&mut visit),
        }
        *cache = ContactCache {
            tube: best_i,
            cell,
            at: *s,
            // NaN (a non-finite point) compares false and leaves no margin.
            gap_m: if second - best > 0.0 {
                second - best
            } else {
                0.0
            },
        };
        if best <= 0.0 || !best.is_finite() {
            SlotContact::FREE
        } else {
            SlotContact {
                penetration_m: best,
                normal: best_n,
            }
        }
    }

    /// `true` if `s` lies in the free region.
    pub fn is_free(&self, s: &SlotVec) -> bool {
        self.contact(s).penetration_m == 0.0
    }
}

/// A uniform grid over the first two slot coordinates; each cell lists the tubes whose
/// bounding box, grown by `reach`, overlaps it (compressed rows: offsets + indices).
#[derive(Clone, Debug)]
struct GridIndex {
    enabled: bool,
    origin: [f64; 2],
    cell_m: f64,
    cols: usize,
    rows: usize,
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl GridIndex {
    /// Below this many tubes a linear scan is as fast as the grid.
    const MIN_TUBES: usize = 12;

    fn new(tubes: &[Tube], dims: usize, reach: f64) -> GridIndex {
        let disabled = GridIndex {
            enabled: false,
            origin: [0.0; 2],
            cell_m: 1.0,
            cols: 0,
            rows: 0,
            offsets: Vec::new(),
            items: Vec::new(),
        };
        if tubes.len() < Self::MIN_TUBES || dims < 2 {
            return disabled;
        }
        let bbox = |t: &Tube| {
            let b = [t.a[0] + t.dir[0] * t.len, t.a[1] + t.dir[1] * t.len];
            let lo = [t.a[0].min(b[0]) - reach, t.a[1].min(b[1]) - reach];
            let hi = [t.a[0].max(b[0]) + reach, t.a[1].max(b[1]) + reach];
            (lo, hi)
        };
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        let mut mean_len = 0.0;
        for t in tubes {
            let (l, h) = bbox(t);
            for k in 0..2 {
                lo[k] = lo[k].min(l[k]);
                hi[k] = hi[k].max(h[k]);
            }
            mean_len += t.len;
        }
        mean_len /= tubes.len() as f64;
        // Cells about the size of a tube's reach keep each list short.
        let cell_m = (2.0 * reach).max(mean_len * 0.5).max(1e-6);
        let cols = (((hi[0] - lo[0]) / cell_m).ceil() as usize).clamp(1, 4096);
        let rows = (((hi[1] - lo[1]) / cell_m).ceil() as usize).clamp(1, 4096);
        let cell_m = ((hi[0] - lo[0]) / cols as f64).max((hi[1] - lo[1]) / rows as f64);
        let cell_of =
            |x: f64, o: f64, n: usize| (((x - o) / cell_m).floor().max(0.0) as usize).min(n - 1);
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); cols * rows];
        for (ti, t) in tubes.iter().enumerate() {
            let (l, h) = bbox(t);
            let (c0, c1) = (cell_of(l[0], lo[0], cols), cell_of(h[0], lo[0], cols));
            let (r0, r1) = (cell_of(l[1], lo[1], rows), cell_of(h[1], lo[1], rows));
            for r in r0..=r1 {
                for c in c0..=c1 {
                    lists[r * cols + c].push(ti as u32);
                }
            }
        }
        let mut offsets = Vec::with_capacity(lists.len() + 1);
        let mut items = Vec::new();
        offsets.push(0);
        for l in &lists {
            items.extend_from_slice(l);
            offsets.push(items.len() as u32);
        }
        GridIndex {
            enabled: true,
            origin: lo,
            cell_m,
            cols,
            rows,
            offsets,
            items,
        }
    }

    /// The cell for a point outside the index (or with the index disabled): the whole list
    /// of tubes is scanned.
    const NO_CELL: u32 = u32::MAX;

    /// The cell of `s`, or [`Self::NO_CELL`] when the whole list must be scanned (index
    /// disabled, or `s` outside the indexed area or in an empty cell).
    fn cell(&self, s: &SlotVec) -> u32 {
        if !self.enabled {
            return Self::NO_CELL;
        }
        let fx = (s[0] - self.origin[0]) / self.cell_m;
        let fy = (s[1] - self.origin[1]) / self.cell_m;
        if !(fx >= 0.0 && fy >= 0.0) || fx >= self.cols as f64 || fy >= self.rows as f64 {
            return Self::NO_CELL;
        }
        let cell = fy as usize * self.cols + fx as usize;
        if self.offsets[cell] == self.offsets[cell + 1] {
            Self::NO_CELL
        } else {
            cell as u32
        }
    }

    /// The tubes of `cell`, or `None` for [`Self::NO_CELL`].
    fn candidates_in(&self, cell: u32) -> Option<&[u32]> {
        if cell == Self::NO_CELL {
            return None;
        }
        let cell = cell as usize;
        let (a, b) = (self.offsets[cell] as usize, self.offsets[cell + 1] as usize);
        Some(&self.items[a..b])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::schema::{HoldDef, WallDef};

    fn slot(points: Vec<Vec<f64>>, tubes: Vec<(usize, usize)>, corners: CornerStyle) -> SlotDef {
        SlotDef {
            coords: vec![Coord::X, Coord::Y],
            lever_m: 0.05,
            clearance_m: 0.025,
            corners,
            points,
            tubes,
            wall: WallDef::default(),
            hold: HoldDef::default(),
            springs: vec![],
        }
    }

    #[test]
    fn square_l_corner_has_a_square_outer_corner() {
        // An L: (0,0) → (0.1,0) → (0.1,0.1). The outer corner (0.125, -0.025) is free with
        // square ends; a point just past it diagonally penetrates by √2·1 mm.
        let def = slot(
            vec![vec![0.0, 0.0], vec![0.1, 0.0], vec![0.1, 0.1]],
            vec![(0, 1), (1, 2)],
            CornerStyle::Square,
        );
        let g = SlotGeometry::new(&def, 0.01);
        assert!(g.is_free(&[0.1249, -0.0249, 0.0]));
        let c = g.contact(&[0.126, -0.026, 0.0]);
        assert!(
            (c.penetration_m - 2f64.sqrt() * 0.001).abs() < 1e-9,
            "{c:?}"
        );
        // Pushing into the side wall of the first tube: 2 mm along -y.
        let c = g.contact(&[0.05, -0.027, 0.0]);
        assert!((c.penetration_m - 0.002).abs() < 1e-12);
        assert!((c.normal[1] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn round_tube_is_a_capsule() {
        let def = slot(
            vec![vec![0.0, 0.0], vec![0.1, 0.0]],
            vec![(0, 1)],
            CornerStyle::Round,
        );
        let g = SlotGeometry::new(&def, 0.01);
        // At 45° beyond the end: distance 0.03 from the end point ⇒ 5 mm outside.
        let r = 0.03 / 2f64.sqrt();
        let c = g.contact(&[0.1 + r, r, 0.0]);
        assert!((c.penetration_m - 0.005).abs() < 1e-12);
        assert!((c.normal[0] - c.normal[1]).abs() < 1e-12);
    }

    #[test]
    fn grid_index_agrees_with_a_linear_scan() {
        // A comb of 20 vertical tubes hanging from a horizontal spine.
        let mut points = vec![];
        let mut tubes = vec![];
        for i in 0..20 {
            points.push(vec![i as f64 * 0.1, 0.0]);
            points.push(vec![i as f64 * 0.1, 0.3]);
            tubes.push((2 * i, 2 * i + 1));
            if i > 0 {
                tubes.push((2 * i - 2, 2 * i));
            }
        }
        let def = slot(points, tubes, CornerStyle::Square);
        let g = SlotGeometry::new(&def, 0.01);
        assert!(g.index.enabled);
        let mut scan = g.clone();
        scan.index.enabled = false;
        for k in 0..2000 {
            let s = [
                (k % 97) as f64 * 0.0201 - 0.03,
                (k / 97) as f64 * 0.016 - 0.03,
                0.0,
            ];
            let expected = scan.contact(&s);
            let mut hint = (k % 7) as u32;
            assert_eq!(
                g.contact_near(&s, &mut hint),
                g.contact(&s),
                "hinted at {s:?}"
            );
            // The index promises the nearest tube only within the margin it was built for.
            if expected.penetration_m < 0.01 {
                assert_eq!(g.contact(&s), expected, "at {s:?}");
            }
        }
    }

    #[test]
    fn cached_queries_along_a_path_equal_fresh_ones_bit_for_bit() {
        // A 6x6 grid of corridors (square ends, so the grid index is on) and one with round
        // ends; a point wanders in small steps through corridors, junctions and walls.
        for corners in [CornerStyle::Square, CornerStyle::Round] {
            let mut points = vec![];
            let mut tubes = vec![];
            for j in 0..6 {
                for i in 0..6 {
                    points.push(vec![i as f64 * 0.1, j as f64 * 0.1]);
                    let k = j * 6 + i;
                    if i > 0 {
                        tubes.push((k - 1, k));
                    }
                    if j > 0 {
                        tubes.push((k - 6, k));
                    }
                }
            }
            let g = SlotGeometry::new(&slot(points, tubes, corners), 0.01);
            assert!(g.index.enabled);
            let mut cache = ContactCache::default();
            let mut s = [0.0, 0.0, 0.0];
            let mut x: u64 = 12345;
            let mut heading: f64 = 0.3;
            let mut shortcuts = 0;
            for _ in 0..20_000 {
                // A splitmix step turns the heading a little; the point bounces off the
                // box around the grid, through corridors, junctions and walls.
                x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
                let r = (x ^ (x >> 29)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
                heading += ((r >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.2;
                for (k, step) in [heading.cos(), heading.sin()].into_iter().enumerate() {
                    s[k] += 2e-4 * step;
                    if !(-0.03..=0.53).contains(&s[k]) {
                        s[k] = s[k].clamp(-0.03, 0.53);
                        heading = if k == 0 {
                            std::f64::consts::PI - heading
                        } else {
                            -heading
                        };
                    }
                }
                let before = cache;
                let cached = g.contact_cached(&s, &mut cache);
                shortcuts += usize::from(before == cache && cached.penetration_m > 0.0);
                assert_eq!(cached, g.contact(&s), "at {s:?}");
            }
            assert!(
                shortcuts > 100,
                "{corners:?}: {shortcuts} queries took the shortcut"
            );
        }
    }
}
